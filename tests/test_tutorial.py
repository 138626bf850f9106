"""Every page of the tutorial runs as written (docs/tutorial/run_tutorial.py): each
console command exits as the page says, and each python block, with the asserts that
state what the page claims (the physics it explains), passes."""

from pathlib import Path

import pytest

from conftest import load_script

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial"
runner = load_script(TUTORIAL / "run_tutorial.py", "run_tutorial")


def test_every_page_is_in_the_index_and_has_code():
    index = (TUTORIAL / "README.md").read_text()
    for page in runner.pages():
        assert f"({page.name})" in index, f"{page.name} is not linked from docs/tutorial/README.md"
        kinds = {kind for kind, _, _ in runner.blocks(page)}
        assert kinds, f"{page.name} has no code to run"


@pytest.mark.parametrize("page", runner.pages(), ids=lambda p: p.stem)
def test_page_runs(page, tmp_path):
    runner.run_page(page, tmp_path)


def test_a_wrong_exit_code_fails_the_page(tmp_path):
    """The runner can fail: a command the page says succeeds but that fails is caught."""
    page = tmp_path / "1-bad.md"
    page.write_text("```console\n$ energymin check missing.toml\n```\n")
    work = tmp_path / "work"
    work.mkdir()
    with pytest.raises(runner.PageError, match="exited 2"):
        runner.run_page(page, work)
    page.write_text("```console\n$ energymin check missing.toml   # exit 2\n```\n"
                    "```python\nassert 1 + 1 == 3\n```\n")
    work2 = tmp_path / "work2"
    work2.mkdir()
    with pytest.raises(runner.PageError, match="AssertionError"):
        runner.run_page(page, work2)
