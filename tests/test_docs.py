"""The user's pages: a short README whose links resolve, and docs that name every option."""

import dataclasses
import re
from pathlib import Path

from biped_marl.workers.cli import options_markdown
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.training.options_cli import option_name
from biped_marl.workers.training.recipes import all_option_names

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def test_the_readme_is_short_and_its_links_resolve():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for target in LINK.findall(page.read_text()):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.relative_to(ROOT)} links {target}"


def test_the_training_page_names_every_option():
    text = (ROOT / "docs" / "training.md").read_text()
    assert options_markdown() in text, "regenerate the table: cli.options_markdown()"
    names = [f.name for f in dataclasses.fields(TrainConfig) if f.name != "overrides"]
    for name in names + [n for n in all_option_names() if n != "stop_on_success"]:
        flag = option_name(name)
        assert f"`{flag}`" in text, f"docs/training.md does not describe {flag}"


def test_no_page_of_the_docs_is_over_four_hundred_lines():
    for page in sorted((ROOT / "docs").rglob("*.md")):
        assert len(page.read_text().splitlines()) <= 400, page.relative_to(ROOT)


def test_every_doc_page_the_readme_promises_exists():
    for name in ("environment", "learners", "training", "reproducibility", "performance",
                 "calibration"):
        assert (ROOT / "docs" / f"{name}.md").is_file()
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert (ROOT / "CHANGELOG.md").is_file()
