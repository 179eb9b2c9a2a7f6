"""The FMUs' algorithms and slave classes.

Every module under this package uses relative imports only, so that
``build_fmus.py`` can vendor each FMU's code under a package name unique to the
FMU and its source content (see ``docs/design.md``, "FMI and packaging rules").
"""
