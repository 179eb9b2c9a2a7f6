"""Thesis replication studies (issue 7): `seasquirt study NAME`."""
