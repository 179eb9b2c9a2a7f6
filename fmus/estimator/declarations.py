"""How an estimator parameter is declared: a dataclass field with its FMU metadata.

The core's fields (config.py) and each part's (parts/*.py) are declared by
:func:`parameter`; :class:`.config.EstimatorConfig` composes them, in that
order, which is the FMU's variable order. From the declarations come the
FMU variables (:func:`declaration`, ``slave.py``), the range checks of
``EstimatorConfig.validate`` and the readme's parameter table
(tests/design_tables.py).
"""

from dataclasses import field, fields

from ..common.parameters import Parameter, declared_type

__all__ = ["SENTINEL", "TIME_BOUNDS", "SCALE_BOUNDS", "parameter", "switch", "declared_fields",
           "declaration", "fmu_description", "fmi_type"]

SENTINEL = -1.0  # a Real parameter left at -1 takes its channel's default
# Real FMU bounds refuse, at the set, the extreme values that would overflow a
# sample count or a covariance (the fuzz found "cannot convert float infinity to
# integer"); the valid ranges are checked later, after the channel defaults.
TIME_BOUNDS = (0.0, 3600.0)  # [s] an hour: far beyond any window or hold
SCALE_BOUNDS = (1e-12, 1e12)
_CHANNEL_SUFFIX = f" ({SENTINEL:g} = channel default)"


def parameter(default, description, unit="", *, valid=None, bounds=None, choices=None,
              channel_default=None, channel_units=None, also=None, table=False):
    """Declare one estimator parameter: a dataclass field with its metadata.

    Parameters
    ----------
    default : float, int, bool or str
        The start value; its Python type gives the FMI type (Real, Integer,
        Boolean, String).
    description : str
        What the parameter does, as the FMU's modelDescription says it (the
        channel-default note and the unit are appended there).
    unit : str
        FMI unit of a Real ("" when dimensionless or when it depends on the channel).
    valid : str, optional
        The range :meth:`EstimatorConfig.validate` enforces after the channel
        defaults are filled in: ``"> 0"``, ``">= 0"`` or an interval such as ``"(0, 1]"``.
    bounds : tuple of (float or None), optional
        Inclusive (low, high) of the FMU variable, refused at the set.
    choices : Choice, optional
        The items of a choice (an Integer 1..n in the FMU; FMU and validation).
    channel_default : str or tuple of (str, int), optional
        Key of CHANNEL_DEFAULTS (with an index into a tuple entry) the value
        takes when left at SENTINEL.
    channel_units : tuple of str, optional
        The (depth, heading) units of a channel-dependent quantity, for the readme.
    also : tuple of (float, str), optional
        One value accepted outside ``valid`` and what it means, e.g. (-1, "never").
    table : bool
        The value comes from a :class:`Table` of the FMU (``ESTIMATOR_TABLES``), not
        from one parameter.

    Returns
    -------
    dataclasses.Field
    """
    metadata = dict(description=description, unit=unit, valid=valid, bounds=bounds,
                    choices=choices, channel_default=channel_default,
                    channel_units=channel_units, also=also, table=table)
    return field(default=default, metadata=metadata)


def declaration(spec) -> Parameter:
    """The FMU parameter a field of :class:`EstimatorConfig` declares (common/parameters.py).

    Its ``valid`` range is left to :meth:`EstimatorConfig.validate`, which applies it
    after the channel defaults are filled in.
    """
    meta = spec.metadata
    type_ = fmi_type(spec)
    return Parameter(spec.name, float(spec.default) if type_ == "Real" else spec.default,
                     fmu_description(spec), unit=meta["unit"] if type_ == "Real" else "",
                     bounds=meta["bounds"], choices=meta["choices"])


def fmu_description(spec) -> str:
    """The modelDescription text of a field (without the unit pythonfmu's base appends)."""
    text = spec.metadata["description"]
    return text + _CHANNEL_SUFFIX if spec.metadata["channel_default"] else text



def fmi_type(spec) -> str:
    """FMI type of a field: Integer for a choice, else from its default's Python type."""
    if spec.metadata["choices"] is not None:
        return "Integer"
    return declared_type(spec.default)


def switch():
    """A part's on/off field: not an FMU parameter, set by the part's ``from_config`` alone."""
    return field(default=False, metadata={"declared": False})


def declared_fields(config_class) -> tuple:
    """The fields of ``config_class`` that :func:`parameter` declared (not its switch)."""
    return tuple(spec for spec in fields(config_class) if spec.metadata.get("declared", True))
