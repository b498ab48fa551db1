"""The docs say what the code does: the embedding transcript is the script's output, every
option of every command is documented, the plugin template runs as the paper protocol, the
Dask commands are shown, every IR-SIM install hint names the pinned version, and no shipped
example calls a measured figure unmeasured."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from arbiter_core.cli.app import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
SHIPPED = [p for folder in ("arbiter_core", "plugins", "sims", "benchmarks", "examples", "docs")
           for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".md", ".yaml", ".toml", ".txt")
           and "__pycache__" not in p.parts] + [ROOT / "README.md"]


def test_the_embedding_transcript_is_the_scripts_output():
    text = (ROOT / "docs" / "embedding.md").read_text(encoding="utf-8")
    block = text.split("$ python examples/embed_callback.py\n", 1)[1].split("\n```", 1)[0]
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "embed_callback.py")], capture_output=True,
                         text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert [ln.rstrip() for ln in out.stdout.strip().splitlines()] == [ln.rstrip() for ln in block.splitlines()]


def commands() -> dict:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return dict(sub.choices)


@pytest.mark.parametrize("name", sorted(commands()))
def test_every_option_of_every_command_is_in_the_docs(name):
    docs = "\n".join(p.read_text(encoding="utf-8") for p in DOCS)
    missing = []
    for action in commands()[name]._actions:
        longs = [o for o in action.option_strings if o.startswith("--") and o != "--help"]
        if longs and not any(re.search(re.escape(o) + r"(?![\w-])", docs) for o in longs):
            missing.append(longs[0])
    assert not missing, f"arbiter {name}: {missing} in no page of docs/ nor the README"


def test_the_plugin_template_runs_as_long_as_the_paper_protocol():
    template = yaml.safe_load((ROOT / "examples" / "plugin-template" / "softmax-vs-idiotypic.yaml").read_text())
    paper = yaml.safe_load((ROOT / "examples" / "paper.yaml").read_text())
    assert template["time_limit"] == paper["time_limit"]


def test_the_docs_show_how_to_start_a_dask_scheduler_and_its_workers():
    text = (ROOT / "docs" / "experiments.md").read_text(encoding="utf-8")
    scheduler = re.search(r"^dask scheduler --port (\d+)", text, re.M)
    assert scheduler and re.search(rf"^dask worker tcp://\S+:{scheduler.group(1)} ", text, re.M)
    assert "--scheduler tcp://" in text


def test_every_ir_sim_install_hint_names_the_pinned_version():
    pin = re.search(r'irsim = \["(ir-sim==[\d.]+)"\]', (ROOT / "pyproject.toml").read_text()).group(1)
    hints = [(p.name, m.group(0)) for p in SHIPPED
             for m in re.finditer(r"pip install ['\"]?ir-sim[^\s'\"`]*", p.read_text(encoding="utf-8"))]
    assert hints and all(h.endswith(pin) for _, h in hints), hints


def test_no_shipped_example_calls_a_figure_not_yet_measured():
    said = [p.name for p in (ROOT / "examples").rglob("*.yaml") if "not yet measured" in p.read_text(encoding="utf-8")]
    assert not said
