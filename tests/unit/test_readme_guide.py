"""The README is a five-minute guide that stays true: its links, commands and example work.

The port tables it once carried live in docs/design.md, generated from ports.py and
checked by tests/unit/test_design.py; this module checks what the README itself claims.
"""

import re
import shlex
import unicodedata
from pathlib import Path

import pytest

from seasquirt.build import discover
from seasquirt.campaign.spec import load_campaign
from seasquirt.cli import build_parser
from seasquirt.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
GUIDES = (README, ROOT / "docs" / "scenarios.md")
MAX_LINE = 100  # [characters] the house's line length, for prose as for code
INLINE_LINK = re.compile(r"\]\(([^)\s]+)\)")
REFERENCE_LINK = re.compile(r"^\[[^\]]+\]: (\S+)$", re.M)
TRACKER_WORDS = re.compile(r"\b(issue|item)s? #?\d+", re.I)


def _blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```$", text, re.S | re.M)


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces to -."""
    text = unicodedata.normalize("NFKC", heading).strip().lower()
    text = "".join(ch for ch in text if ch.isalnum() or ch in " -_")
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    headings = re.findall(r"^#{1,6} (.+?)\s*$", path.read_text(), re.M)
    return {_slug(h) for h in headings} | set(re.findall(r'<a id="([^"]+)"', path.read_text()))


def _targets(text: str) -> list[str]:
    return INLINE_LINK.findall(text) + REFERENCE_LINK.findall(text)


@pytest.mark.parametrize("guide", GUIDES, ids=lambda p: p.name)
def test_no_line_is_longer_than_the_house_allows(guide):
    long = [(n, len(line)) for n, line in enumerate(guide.read_text().splitlines(), 1)
            if len(line) > MAX_LINE]
    assert not long, f"{guide.name}: lines over {MAX_LINE} characters (line, length): {long}"


@pytest.mark.parametrize("guide", GUIDES, ids=lambda p: p.name)
def test_every_relative_link_reaches_a_file_and_its_heading(guide):
    for target in _targets(guide.read_text()):
        if re.match(r"[a-z]+://", target):
            continue
        path, _, anchor = target.partition("#")
        file = (guide.parent / path).resolve() if path else guide
        assert file.exists(), f"{guide.name} links to {target!r}: no such file"
        if anchor:
            assert anchor in _anchors(file), (
                f"{guide.name} links to {target!r}: {file.name} has no heading with that anchor")


@pytest.mark.parametrize("guide", GUIDES, ids=lambda p: p.name)
def test_no_tracker_words(guide):
    found = TRACKER_WORDS.findall(guide.read_text())
    assert not found, f"{guide.name} names tracker entries; say what the thing is instead"


def test_the_figure_is_a_committed_document_figure():
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README.read_text())
    assert len(figures) == 1, "the README opens with exactly one figure"
    assert figures[0].startswith("docs/figures/"), (
        "the README's figure must be one the repository keeps (docs/figures/), not a result")
    assert (ROOT / figures[0]).stat().st_size > 0


def test_every_registered_fmu_has_a_row_linking_its_readme():
    text = README.read_text()
    definitions = dict(re.findall(r"^\[([^\]]+)\]: (\S+)$", text, re.M))
    rows = dict(re.findall(r"^\| \[(\w+)\](?:\[(\w+)\])? \|", text, re.M))
    for spec in discover():
        assert spec.model_name in rows, f"the README's FMU table lacks {spec.model_name}"
        label = rows[spec.model_name] or spec.model_name
        assert definitions.get(label) == f"fmus/{spec.readme}", (
            f"the README's row of {spec.model_name} must link fmus/{spec.readme}")


def _command_lines():
    for block in _blocks(README.read_text(), "sh"):
        for line in block.splitlines():
            words = shlex.split(line, comments=True)
            if words and words[0] == "seasquirt":
                yield words[1:]


def test_the_command_sheet_parses_with_the_cli(capsys):
    commands = list(_command_lines())
    named = {words[0] for words in commands}
    for required in ("run", "campaign", "learning", "beyond", "study", "grade", "check", "new",
                     "export"):
        assert required in named, f"the README's command sheet lacks `seasquirt {required}`"
    parser = build_parser()
    for words in commands:
        try:
            parser.parse_args(words)
        except SystemExit:
            pytest.fail(f"the README's `seasquirt {' '.join(words)}` does not parse: "
                        f"{capsys.readouterr().err.strip()}")


def test_make_run_and_make_test_are_the_whole_start():
    quick_start = README.read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    (block,) = _blocks(quick_start, "sh")
    assert [shlex.split(line, comments=True) for line in block.splitlines()] == \
        [["make", "run"], ["make", "test"]]


def test_the_scenario_examples_load(tmp_path):
    examples = _blocks(README.read_text(), "toml") + _blocks(GUIDES[1].read_text(), "toml")
    scenarios = [e for e in examples if "[components." in e]
    campaigns = [e for e in examples if "[fixed]" in e or "[parameters]" in e]
    assert scenarios and campaigns
    for number, example in enumerate(scenarios):
        path = tmp_path / f"example{number}.toml"
        path.write_text(example)
        scenario = load_scenario(str(path))
        assert scenario.components, f"example {number} loads no component"
    for number, example in enumerate(campaigns):
        path = tmp_path / f"campaign{number}.toml"
        path.write_text(example)
        assert load_campaign(str(path)).runs > 0
