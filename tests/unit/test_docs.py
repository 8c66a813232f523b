"""The documentation's shape: a README a newcomer reads in minutes, the rest in docs/, every
fenced block named (``python`` runs: tests/integration/test_composition.py runs each), every
relative link to a file and a heading that exist."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
#: The languages a fence may name: ``python`` blocks run as written, the others are shown.
FENCES = {"python", "bash", "text", "yaml"}


def _fences(page: Path) -> list[tuple[int, str]]:
    """(line, language) of every opening fence of ``page``."""
    opening, found = True, []
    for number, line in enumerate(page.read_text().splitlines(), 1):
        if line.startswith("```"):
            if opening:
                found.append((number, line[3:].strip()))
            opening = not opening
    assert opening, f"{page.name}: a fence left open"
    return found


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)  # no headings in code
    return {_slug(h) for h in re.findall(r"^#+ (.*)$", text, re.M)}


def test_the_readme_is_under_300_lines_and_links_every_page_of_docs():
    text = README.read_text()
    assert len(text.splitlines()) < 300
    for page in PAGES[1:]:
        assert f"](docs/{page.name}" in text, page.name
    assert not re.search(r"issue #\d", text, re.I), "the README says what, not which issue"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_fenced_block_names_its_language(page):
    """An unnamed fence could hide a Python block from the snippet test: a block not meant to run
    is fenced as ``text``."""
    unnamed = [(n, lang) for n, lang in _fences(page) if lang not in FENCES]
    assert not unnamed, f"{page.name}: fences without a known language at lines {unnamed}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_relative_link_names_a_file_and_a_heading_that_exist(page):
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+:", target):
            continue  # https://...
        path, _, anchor = target.partition("#")
        linked = (page.parent / path).resolve() if path else page
        assert linked.exists(), f"{page.name}: {target} names no file"
        if anchor:
            assert anchor in _anchors(linked), f"{page.name}: {target} names no heading of {linked.name}"
