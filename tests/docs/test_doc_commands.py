"""Every shell command shown in README.md and docs/*.md still parses and runs.

The collector reads the fenced code blocks of those files (shell blocks and blocks
without a language) and takes each line that starts with ``sgeval``, ``python``,
``python3``, ``make``, ``bash`` or ``pip``, with its continuation lines (a trailing
backslash, or an indented line that starts with ``[`` or ``--``, as in a synopsis).

Each command then gets one test (its id is ``file:line``, e.g. ``reproduction.md:38``):

* an ``sgeval`` command must parse, as written, with the real parser
  (:func:`sgeval.cli.main.build_parser`); a synopsis has its ``[optional]`` groups
  expanded and its placeholders (``DIR``, ``N``, ``a|b``, ``...``) filled first;
* its budget flags are then set from :data:`BUDGETS`, by subcommand (one seed, two
  trials, five actions, the "last" predictor, one job, a tmp ``--out``), the result
  must parse again, and it runs as a subprocess of the venv's console script in a tmp
  folder: exit status 0, and the ``--out`` folder written;
* a ``python`` script or module gets its budget from :data:`SCRIPT_BUDGETS` and runs
  the same way (its own argparse rejects a flag that no longer exists);
* a command that cannot run in a test is in :data:`NOT_RUN` with the reason, and gets a
  static check instead (``make -n TARGET``, ``bash -n SCRIPT``; an ``sgeval`` command
  must parse, and ``sgeval report DIR`` needs a run folder at ``DIR`` in the repo).

A documented command that is in none of these tables fails its test, and so does an
entry of :data:`NOT_RUN` that no document shows any more.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest

from sgeval.cli.main import build_parser

REPO = Path(__file__).resolve().parents[2]
DOC_FILES = (REPO / "README.md", *sorted((REPO / "docs").glob("*.md")))
SHELL_LANGS = frozenset({"", "bash", "sh", "shell", "console"})
COMMAND_WORDS = frozenset({"sgeval", "python", "python3", "make", "bash", "pip"})
FENCE = re.compile(r"^\s*(```+|~~~+)\s*([\w+-]*)")
TIMEOUT_S = 600

# -- the tiny-budget rule ------------------------------------------------------------------


@dataclass(frozen=True)
class IfGiven:
    """A budget value set only where the command gives the flag (never added)."""

    value: str


Value = str | tuple[str, ...] | bool | IfGiven  # True: a bare flag
Budget = Mapping[str, Value]

_LOCAL: Budget = {"--jobs": "1", "--no-progress": True}
_TABLE5: Budget = {"--seeds": "1", "--predictor": "last", **_LOCAL}
# quick and sweep accept every Table 9 option; a Table 5 run ignores them
_TABLE9: Budget = {
    "--seeds": "1",
    "--trials": "2",
    "--switch-after": "1",
    "--max-steps": "5",
    "--predictor": "last",
    **_LOCAL,
}

BUDGETS: dict[tuple[str, ...], Budget] = {
    ("reproduce", "table5"): _TABLE5,
    ("reproduce", "table9"): _TABLE9,
    ("reproduce", "quick"): _TABLE9,
    ("sweep", "table5"): _TABLE5,
    ("sweep", "table9"): _TABLE9,
    # bench has no --predictor: the fast engine keeps SGE cheap; >= 2 seeds for the CIs
    ("bench", "noisy-tv"): {
        "--seeds": "2",
        "--episodes": "1",
        "--max-steps": "5",
        "--engine": "fast",
        **_LOCAL,
    },
    ("bench", "vibration-grid"): {
        "--seeds": "2",
        "--trials": "2",
        "--switch-after": "1",
        "--max-steps": "5",
        "--engine": "fast",
        **_LOCAL,
    },
    # --smoke: the "last" predictor, 2 envs x 128 steps; 256 frames is one rollout. Every
    # arm runs, on the noisy-TV env alone (the documented --envs still had to parse)
    ("bench", "minigrid"): {
        "--smoke": True,
        "--seeds": "1",
        "--frames": "256",
        "--envs": "doorkey-tv",
    },
    # one zone of the three: the LP audit in full takes minutes on a loaded machine
    ("audit", "table5"): {"--zone": "small"},
    ("readings",): {},
}
SLOW = frozenset({("audit", "table5"), ("bench", "minigrid"), ("reproduce", "quick")})

# keyed by the script's path in the repo, or "-m MODULE"
SCRIPT_BUDGETS: dict[str, Budget] = {
    "examples/sb3_sge.py": {"--steps": "64", "--n-steps": "64", "--n-epochs": "1"},
    "examples/cleanrl_ppo_intrinsic.py": {
        "--total-timesteps": "32",
        "--num-envs": "1",
        "--num-steps": "32",
        "--update-epochs": "1",
        "--sge-predictor": "last",
    },
    # reads the study folder relative to the working directory: none in the tmp folder,
    # so every section reports "Pending" (the real study is hours of work)
    "studies/summarize_family.py": {},
    "benchmarks/bench_table9.py": {
        "--seeds": "1",
        "--trials": "2",
        "--switch-after": "1",
        "--jobs": "1",
    },
    "-m sgeval.envs": {"--stats": IfGiven("2")},
}

NOT_RUN: dict[str, str] = {
    "make reproduce": "builds .venv from nothing and installs sgeval; the command it then "
    "runs, `sgeval reproduce quick --out runs/quick`, is run from docs/reproduction.md",
    "make test": "builds the dev .venv and runs ruff, mypy and the whole suite (this test "
    "included)",
    "bash studies/table9_family.sh": "the pre-registered family study: hours on 2 cores",
    "sgeval report studies/minigrid/full": "rewrites report.md of the committed 50-unit "
    "MiniGrid study; `sgeval report` on a MiniGrid folder is tested in "
    "tests/benchmark/test_minigrid.py",
}

# placeholders of a synopsis; "..." takes a value the option accepts
PLACEHOLDERS = {"N": "1", "K": "0"}
ELLIPSIS = {"reproduce": "proposed", "sweep": "proposed", "bench": "sge-proposed"}
OUT_PLACEHOLDERS = frozenset({"DIR", "OUT"})

# -- collecting the commands ---------------------------------------------------------------


@dataclass(frozen=True)
class DocCommand:
    """One documented command: where it is and its text (comments removed)."""

    doc: str
    line: int
    words: tuple[str, ...]

    @property
    def id(self) -> str:
        """``file:line`` (the file's name alone: a ``/`` in an id defeats selecting the
        test by its node id on the command line)."""
        return f"{Path(self.doc).name}:{self.line}"

    @property
    def tokens(self) -> list[str]:
        return list(self.words)

    @property
    def key(self) -> str:
        """The command as one line (the key of :data:`NOT_RUN`)."""
        return " ".join(self.words)


def commands_in(text: str, doc: str) -> Iterator[DocCommand]:
    """The shell commands of the fenced shell blocks of one Markdown text."""
    lines = text.splitlines()
    lang: str | None = None  # None: outside a fence
    i = 0
    while i < len(lines):
        fence = FENCE.match(lines[i])
        if fence:
            lang = fence.group(2).lower() if lang is None else None
            i += 1
            continue
        stripped = lines[i].strip().removeprefix("$ ")
        words = stripped.split(maxsplit=1)
        if lang in SHELL_LANGS and words and words[0] in COMMAND_WORDS:
            start, parts = i + 1, [stripped]
            while i + 1 < len(lines):
                nxt = lines[i + 1]
                if parts[-1].endswith("\\"):
                    parts[-1] = parts[-1][:-1]
                elif nxt[:1].isspace() and nxt.strip().startswith(("[", "--")):
                    pass  # a synopsis goes on on an indented line
                else:
                    break
                i += 1
                parts.append(nxt.strip())
            words_ = tuple(w for p in parts for w in shlex.split(p, comments=True))
            yield DocCommand(doc, start, words_)
        i += 1


def documented_commands() -> list[DocCommand]:
    return [
        cmd
        for path in DOC_FILES
        for cmd in commands_in(path.read_text(encoding="utf-8"), str(path.relative_to(REPO)))
    ]


COMMANDS = documented_commands()

# -- turning a documented command into a budgeted one ----------------------------------------


def expand_synopsis(tokens: list[str], out: Path) -> list[str]:
    """Drop the brackets of the ``[optional]`` groups (all are kept) and fill the
    placeholders."""
    flat = [t.strip("[]") for t in tokens]
    flat = [t for t in flat if t]
    command = next((t for t in flat[1:] if not t.startswith("-")), "")
    filled = []
    for tok in flat:
        if tok in OUT_PLACEHOLDERS:
            tok = str(out)
        elif tok in PLACEHOLDERS:
            tok = PLACEHOLDERS[tok]
        elif tok == "...":
            assert command in ELLIPSIS, f"no value for '...' in a {command!r} command"
            tok = ELLIPSIS[command]
        elif "|" in tok:
            tok = tok.split("|")[0]
        filled.append(tok)
    return filled


def set_option(tokens: list[str], flag: str, value: Value) -> list[str]:
    """``tokens`` with ``flag`` (and its values) removed, then ``flag value`` appended."""
    given = any(t == flag or t.startswith(flag + "=") for t in tokens)
    if isinstance(value, IfGiven):
        if not given:
            return tokens
        value = value.value
    kept: list[str] = []
    i = 0
    while i < len(tokens):
        if tokens[i] == flag:
            i += 1
            while value is not True and i < len(tokens) and not tokens[i].startswith("-"):
                i += 1  # the values of the documented flag
            continue
        if not tokens[i].startswith(flag + "="):
            kept.append(tokens[i])
        i += 1
    values = [] if value is True else [value] if isinstance(value, str) else list(value)
    return [*kept, flag, *values]


def with_budget(tokens: list[str], budget: Budget) -> list[str]:
    for flag, value in budget.items():
        tokens = set_option(tokens, flag, value)
    return tokens


def parse_sgeval(args: list[str]) -> argparse.Namespace:
    """Parse with the real parser; a parser error fails the test with its message."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            return build_parser().parse_args(args)
    except SystemExit:
        pytest.fail(f"`sgeval {' '.join(args)}` does not parse: {err.getvalue().strip()}")


def subcommand(ns: argparse.Namespace) -> tuple[str, ...]:
    second = ns.experiment if ns.command == "sweep" else getattr(ns, "target", None)
    second = getattr(ns, "benchmark", second)
    return (ns.command,) if second is None else (ns.command, second)


def sgeval_argv() -> list[str]:
    script = Path(sys.executable).with_name("sgeval")
    return [str(script)] if script.exists() else [sys.executable, "-m", "sgeval.cli"]


def script_key(args: list[str]) -> str:
    return f"-m {args[1]}" if args[0] == "-m" else args[0]


def run(argv: list[str], cwd: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, check=False
    )
    assert proc.returncode == 0, (
        f"`{shlex.join(argv)}` exited {proc.returncode}\n"
        f"--- stdout\n{proc.stdout[-3000:]}\n--- stderr\n{proc.stderr[-3000:]}"
    )


def out_of(tokens: list[str]) -> str | None:
    return tokens[tokens.index("--out") + 1] if "--out" in tokens else None


# -- the tests -------------------------------------------------------------------------------


def _marks(cmd: DocCommand) -> list[pytest.MarkDecorator]:
    tokens = cmd.tokens
    if tokens[0] != "sgeval" or cmd.key in NOT_RUN:
        return []
    words = tuple(t.strip("[]") for t in tokens[1:] if not t.startswith(("-", "[")))
    if any(words[: len(key)] == key for key in SLOW):
        return [pytest.mark.slow]
    return []


_done: dict[str, str] = {}  # command key -> id of the test that ran it


@pytest.mark.parametrize("cmd", [pytest.param(c, id=c.id, marks=_marks(c)) for c in COMMANDS])
def test_documented_command_runs(cmd: DocCommand, tmp_path: Path) -> None:
    tokens = cmd.tokens
    if cmd.key in NOT_RUN:
        static_check(tokens)
        return
    out = tmp_path / "out"
    if tokens[0] == "sgeval":
        args = expand_synopsis(tokens, out)[1:]
        key = subcommand(parse_sgeval(args))
        if key not in BUDGETS:
            pytest.fail(f"{cmd.id}: `{cmd.key}` has no budget in BUDGETS and is not in NOT_RUN")
        args = with_budget(args, BUDGETS[key])
        parse_sgeval(args)
        argv = [*sgeval_argv(), *args]
    elif tokens[0] in ("python", "python3"):
        args = expand_synopsis(tokens, out)[1:]
        key_ = script_key(args)
        if key_ not in SCRIPT_BUDGETS:
            pytest.fail(f"{cmd.id}: `{cmd.key}` has no budget in SCRIPT_BUDGETS (or NOT_RUN)")
        if not key_.startswith("-m "):
            assert (REPO / key_).is_file(), f"{cmd.id}: {key_} does not exist"
            args[0] = str(REPO / key_)
        args = with_budget(args, SCRIPT_BUDGETS[key_])
        argv = [sys.executable, *args]
    else:
        pytest.fail(f"{cmd.id}: `{cmd.key}` can run in no test: add it to NOT_RUN with why")
    if cmd.key in _done:  # the same command shown twice: it parsed, and one run proves both
        return
    run(argv, tmp_path)
    folder = out_of(args)
    if folder is not None:
        written = tmp_path / folder
        assert written.is_dir() and any(written.iterdir()), f"{cmd.id}: nothing in {folder}"
    _done[cmd.key] = cmd.id


def static_check(tokens: list[str]) -> None:
    """What a command that cannot run still gets: its target or script exists."""
    if tokens[0] == "make":
        make = shutil.which("make")
        if make is None:
            pytest.skip("make is not installed")
        subprocess.run([make, "-n", *tokens[1:]], cwd=REPO, check=True, capture_output=True)
    elif tokens[0] == "bash":
        script = REPO / tokens[1]
        assert script.is_file(), f"{tokens[1]} does not exist"
        subprocess.run(["bash", "-n", str(script)], check=True)
    elif tokens[0] == "sgeval":
        parse_sgeval(tokens[1:])  # it still parses with the real parser
        if tokens[1] == "report":
            assert (REPO / tokens[2] / "config.json").is_file(), f"{tokens[2]} holds no run"
    else:
        pytest.fail(f"no static check for `{' '.join(tokens)}`")


def test_every_not_run_entry_is_still_documented() -> None:
    keys = {c.key for c in COMMANDS}
    assert sorted(set(NOT_RUN) - keys) == []


def test_every_script_budget_is_still_documented() -> None:
    scripts = {script_key(c.tokens[1:]) for c in COMMANDS if c.tokens[0] in ("python", "python3")}
    assert sorted(set(SCRIPT_BUDGETS) - scripts) == []


def test_the_docs_show_the_commands_this_test_relies_on() -> None:
    """The collector finds commands (an empty list would prove nothing)."""
    keys = {c.key for c in COMMANDS}
    assert "make reproduce" in keys
    assert any(k.startswith("sgeval reproduce table9 ") for k in keys)
    assert any(k.startswith("sgeval bench minigrid ") for k in keys)
    assert len(COMMANDS) >= 10


def test_collector_reads_fences_continuations_and_synopses() -> None:
    text = "\n".join(
        [
            "```bash",
            "sgeval reproduce table5 --out runs/t5   # a comment",
            "sgeval sweep --experiment table5 \\",
            "    --grid A7=ar-1,time --out runs/sw",
            "```",
            "sgeval readings   (prose, outside a fence)",
            "```python",
            "python = 1",
            "```",
            "```",
            "sgeval bench noisy-tv --out DIR [--seeds 10]",
            "                      [--engine exact|fast]",
            "VibrationGrid(layouts=None)",
            "```",
        ]
    )
    found = [(c.line, c.key) for c in commands_in(text, "x.md")]
    assert found == [
        (2, "sgeval reproduce table5 --out runs/t5"),
        (3, "sgeval sweep --experiment table5 --grid A7=ar-1,time --out runs/sw"),
        (11, "sgeval bench noisy-tv --out DIR [--seeds 10] [--engine exact|fast]"),
    ]


def test_budget_replaces_values_and_fills_placeholders(tmp_path: Path) -> None:
    tokens = shlex.split("sgeval bench noisy-tv --out DIR [--seeds 10] [--methods ...] [--quick]")
    args = expand_synopsis(tokens, tmp_path)
    assert args == [
        "sgeval",
        "bench",
        "noisy-tv",
        "--out",
        str(tmp_path),
        "--seeds",
        "10",
        "--methods",
        "sge-proposed",
        "--quick",
    ]
    budgeted = with_budget(args[1:], {"--seeds": "2", "--methods": ("none", "count")})
    assert budgeted[-5:] == ["--seeds", "2", "--methods", "none", "count"]
    assert budgeted.count("--seeds") == 1 and "sge-proposed" not in budgeted
    assert subcommand(parse_sgeval(budgeted)) == ("bench", "noisy-tv")
