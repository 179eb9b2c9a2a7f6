"""The command line registers every sub-command by name; a missing module is an error."""

import subprocess
import sys

import pytest

from seasquirt.cli import COMMANDS, build_parser


def test_every_command_is_registered_in_order():
    usage = build_parser().format_usage()
    assert "{" + ",".join(COMMANDS) + "}" in usage, usage


@pytest.mark.parametrize("command", COMMANDS)
def test_each_command_has_its_parser(command, capsys):
    with pytest.raises(SystemExit) as raised:
        build_parser().parse_args([command, "--help"])
    assert raised.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: seasquirt {command}")


def test_a_missing_command_module_fails_loudly():
    # `import seasquirt.studies.learning` now raises, as a deleted or renamed module would.
    code = ("import sys; sys.modules['seasquirt.studies.learning'] = None\n"
            "import seasquirt.cli")
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               timeout=120)
    assert completed.returncode != 0
    assert "seasquirt.studies.learning" in completed.stderr and "Error" in completed.stderr
