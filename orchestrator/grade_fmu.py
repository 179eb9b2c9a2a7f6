"""The FMU a grade flies: checked up front, and the scenario that puts it in a controller's place.

:func:`read_user_fmu` refuses, each in one line, a file that is missing, not
an FMU, not FMI 2.0, not co-simulation, or without a binary for this
platform. :func:`write_grade_scenario` writes ``DIR/scenario.toml``::

    extends = ["autonomous"]          # or the profile
    [components.controller_depth]
    fmu = "/absolute/path/Mine.fmu"
    unset = ["channel"]               # every inherited parameter the FMU lacks

and :func:`dry_load` loads that scenario once (in a child process where runs
have a time limit), so a scenario the FMU cannot fly is one error before any
run, in the master's words, not a table of failed runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .campaign.spec import CampaignError
from .fmu_lookup import read_fmu_description
from .results import atomic_write_text, file_sha256
from .scenario import ScenarioError, load_scenario

__all__ = ["GradeError", "UserFmu", "CHANNELS", "DEFAULT_PROFILE", "SCENARIO_FILE",
           "read_user_fmu", "controller_component", "unset_parameters", "grade_scenario_text",
           "write_grade_scenario", "dry_load"]

CHANNELS = ("depth", "heading")
DEFAULT_PROFILE = "autonomous"
SCENARIO_FILE = "scenario.toml"


class GradeError(CampaignError):
    """A grade cannot start: the FMU, the profile or the output folder; one line saying why."""


@dataclass(frozen=True)
class UserFmu:
    """The FMU being graded.

    Attributes
    ----------
    path : Path
        Absolute path of the .fmu file.
    name : str
        Its modelName (the grade's row label).
    sha256 : str
        SHA-256 of the file.
    variables : dict
        {variable name: causality} of its modelDescription.
    """

    path: Path
    name: str
    sha256: str
    variables: dict


def read_user_fmu(reference) -> UserFmu:
    """Check that ``reference`` is an FMI 2.0 co-simulation FMU that runs here; read it.

    Raises
    ------
    GradeError
        The file is missing, not a zip archive, has no readable
        modelDescription.xml, is not FMI 2.0, has no co-simulation interface, or
        no binary for this platform.
    """
    import fmpy

    path = Path(reference).expanduser().absolute()
    if not path.is_file():
        raise GradeError(f"FMU file {str(reference)!r} does not exist (looked for {path})")
    try:
        description = read_fmu_description(path, validate=False)
    except ScenarioError as error:
        raise GradeError(str(error)) from None
    platforms = fmpy.supported_platforms(str(path))
    if fmpy.platform not in platforms:
        raise GradeError(f"{path} has no binary for this platform ({fmpy.platform}); it has: "
                         f"{', '.join(platforms) or 'none'}")
    return UserFmu(path=path, name=description.modelName or path.stem, sha256=file_sha256(path),
                   variables={v.name: v.causality for v in description.modelVariables})


def controller_component(channel: str) -> str:
    """The scenario component of a channel's controller: ``controller_depth`` or ``_heading``."""
    if channel not in CHANNELS:
        raise GradeError(f"--channel {channel!r} must be one of {', '.join(CHANNELS)}")
    return f"controller_{channel}"


def unset_parameters(profile, component: str, fmu: UserFmu) -> list:
    """The parameters the profile gives ``component`` that ``fmu`` cannot take, in order.

    A parameter is taken if the FMU declares a variable of that name as a
    parameter or an input (what the master sets before initialization).
    """
    settable = {name for name, causality in fmu.variables.items()
                if causality in ("parameter", "input")}
    return [name for name in profile.components[component].parameters if name not in settable]


def _toml_string(text: str) -> str:
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"') + '"'


def grade_scenario_text(fmu: UserFmu, channel: str, profile: str = DEFAULT_PROFILE) -> str:
    """The TOML of the grade's scenario: ``profile`` with ``fmu`` as the channel's controller.

    Raises
    ------
    GradeError
        The profile does not load or has no controller of that channel.
    """
    component = controller_component(channel)
    try:
        base = load_scenario(profile)
    except ScenarioError as error:
        raise GradeError(f"--profile {profile!r}: {error}") from None
    if component not in base.components:
        raise GradeError(f"--profile {profile!r} ({base.source}) has no component "
                         f"{component!r} for the user's {channel} controller to replace")
    reference = str(Path(profile).absolute()) if Path(profile).is_file() else profile
    unset = unset_parameters(base, component, fmu)
    lines = [f"# Written by `seasquirt grade`: {fmu.name} flies the {channel} channel of "
             f"{profile}.",
             f"# FMU SHA-256 {fmu.sha256}",
             f"name = {_toml_string('grade-' + fmu.name)}",
             f"description = {_toml_string(f'{profile} with {fmu.name} as {component}')}",
             f"extends = [{_toml_string(reference)}]", "",
             f"[components.{component}]", f"fmu = {_toml_string(fmu.path)}"]
    if unset:  # parameters the profile set for its own controller, which this FMU lacks
        lines.append("unset = [" + ", ".join(_toml_string(name) for name in unset) + "]")
    return "\n".join(lines) + "\n"


def write_grade_scenario(out_dir: Path, fmu: UserFmu, channel: str,
                         profile: str = DEFAULT_PROFILE, started: bool = False) -> Path:
    """Write ``out_dir/scenario.toml`` (:func:`grade_scenario_text`); return its path.

    ``started``: ``out_dir`` already holds runs of a grade. Its scenario must
    then be this one, word for word (same FMU build, channel and profile), or
    the grade would mix two controllers' runs in one table.
    """
    path = Path(out_dir) / SCENARIO_FILE
    text = grade_scenario_text(fmu, channel, profile)
    if started and path.is_file() and path.read_text() != text:
        raise GradeError(f"{out_dir} holds the grade of another FMU build, channel or profile "
                         f"(its {SCENARIO_FILE} differs from this grade's): choose another "
                         "--out, or remove that folder to grade afresh")
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    if not path.is_file() or path.read_text() != text:
        atomic_write_text(path, text)
    return path


def dry_load(scenario_path: str, fmu_dir: str | None = None) -> str:
    """Load the scenario's FMUs and wire them, then free them; the error, or "" if none.

    Run before a grade's campaigns (in a child process when runs have a time
    limit), so a scenario the FMU cannot fly stops the grade with the master's
    own message instead of failing every run.
    """
    from .master import Master, SimulationError

    try:
        master = Master(load_scenario(scenario_path), fmu_dir=Path(fmu_dir) if fmu_dir else None)
    except ScenarioError as error:
        return str(error)
    except SimulationError as error:  # a status the FMU returned while it was set up
        return error.brief
    except Exception as error:  # noqa: BLE001 - an FMU that fails to instantiate
        return f"{type(error).__name__}: {error}"
    master.close()
    return ""
