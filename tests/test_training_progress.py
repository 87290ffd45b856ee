"""The trainer's progress and curves: progress lines with steps/s and ETA on stderr, progress.csv with the
columns docs/training.md names and monotone env steps, and the committed plotting module draws it."""

import csv
import io
import re

from conftest import REPO_ROOT

from shepherd_core.learn import plot_curve
from shepherd_core.learn.ppo import parse_args, train
from shepherd_core.learn.ppo_config import PPOConfig
from shepherd_core.learn.progress import Progress, count, duration
from shepherd_core.params import load_params, load_training

COLUMNS = [  # progress.csv's header, as docs/training.md describes it
    "update",
    "env_steps",
    "wall_s",
    "steps_per_s",
    "episodes",
    "success_rate_recent",
    "return_recent",
    "length_recent",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "std",
    "clip_fraction",
    "explained_variance",
]
UPDATES = 4
LINE = re.compile(
    r"^(?P<label>\S+): (?P<steps>[\d.]+k?)/(?P<total>[\d.]+k?) env steps \(\d+%\), (?P<rate>\d+) steps/s, "
    r"success (?P<success>[\d.]+ \(last \d+ episodes\), return \S+|n/a \(no episode finished\)), "
    r"episodes \d+, elapsed \S+, ETA \S+$"
)


def test_a_short_run_prints_progress_lines_and_writes_progress_csv(tmp_path, capsys):
    # 4 updates of 4 envs x 32 steps with 40-step episodes (episodes end within the run): about a second.
    config = PPOConfig(
        num_envs=4,
        num_steps=32,
        num_minibatches=2,
        update_epochs=1,
        total_steps=UPDATES * 128,
        seed=0,
        checkpoint_every=100,
        polish_steps=0,
    )
    run = tmp_path / "run"
    train(config, run, load_params(), load_training(episode_steps_1h1t=40), progress=True, progress_every_s=0)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == UPDATES, lines  # every update (progress_every_s=0) on a stream that is no terminal
    matches = [LINE.match(line) for line in lines]
    assert all(matches), lines
    assert [m["steps"] for m in matches] == ["128", "256", "384", "512"]
    assert {m["total"] for m in matches} == {"512"} and {m["label"] for m in matches} == {str(run)}
    assert all(int(m["rate"]) > 0 for m in matches)
    assert lines[-1].endswith("ETA 0s") and not matches[-1]["success"].startswith("n/a")

    with open(run / "progress.csv") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert reader.fieldnames == COLUMNS
    steps = [int(r["env_steps"]) for r in rows]
    assert steps == sorted(set(steps)) and len(steps) == UPDATES and steps[-1] == UPDATES * 128
    walls = [float(r["wall_s"]) for r in rows]
    assert walls == sorted(walls) and all(float(r["steps_per_s"]) > 0 for r in rows)

    out = tmp_path / "curves.png"
    assert plot_curve.main([str(run), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_progress_lines_come_every_few_seconds_and_the_last_one_always():
    stream = io.StringIO()
    shown = Progress("runs/x", 4000, every_s=3600.0, stream=stream)
    for k in range(1, 5):
        shown.update(1000 * k, 0.5, -10.0, k, k)
    lines = stream.getvalue().splitlines()
    assert [line.split(" env steps")[0] for line in lines] == ["runs/x: 1k/4k", "runs/x: 4k/4k"]
    assert "success 0.500 (last 4 episodes)" in lines[-1] and lines[-1].endswith("ETA 0s")
    silent = io.StringIO()
    Progress("runs/x", 4000, enabled=False, stream=silent).update(4000, 0.5, -10.0, 1, 1)
    assert silent.getvalue() == ""


def test_a_terminal_gets_the_bar():
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    stream = Terminal()
    shown = Progress("runs/x", 4000, every_s=0.0, stream=stream)
    shown.update(2000, 0.25, -10.0, 3, 3)
    shown.close()
    text = stream.getvalue()
    assert "2.00k/4.00k" in text and "step/s" in text and "success=0.250" in text and "env steps (" not in text


def test_formats_and_the_flag():
    assert [duration(s) for s in (3.2, 123, 3723, float("nan"))] == ["3s", "2m03s", "1h02m03s", "?"]
    assert [count(n) for n in (950, 32768, 3.28e6, 1.2e8)] == ["950", "32.8k", "3.28M", "120M"]
    assert parse_args(["--progress-every", "30"])[1].progress_every == 30.0
    assert parse_args([])[1].progress_every == 10.0


def test_the_docs_name_every_progress_csv_column():
    docs = (REPO_ROOT / "docs" / "training.md").read_text()
    section = docs.split("## Progress and training curves", 1)[1].split("\n## ", 1)[0]
    assert all(f"`{c}`" in section for c in COLUMNS), [c for c in COLUMNS if f"`{c}`" not in section]
    assert "scripts/plot_training" in section
