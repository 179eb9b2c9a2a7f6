"""SeaSquirtEstimator: EKF (4.1.3-4.1.14) or RLS/NLMS/OEM plus the supervisor.

The supervisor: FBI, Table 5.1, excitation, reference model, safety net; the options beyond
the thesis are its parts (parts/).
"""
