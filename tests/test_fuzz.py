"""Fuzzing of configs, study files, run files and CLI arguments (hypothesis, seeded).

The contract under test: any input gives exit status 0, or exit status 2 with exactly one
line ``error: ...`` on stderr; never a traceback, never an exception escaping ``main()``,
never a hang (tests/fuzz_support.py: every call runs under a 30 s alarm), and JSON output
is strict (no NaN or Infinity). Load functions raise ConfigError or return.

Every test is derandomized (the same examples on every run), writes no example database,
and runs a fixed number of examples; ``FUZZ_SCALE=10`` multiplies the random ones for a
deeper search (about 4 min; it found the sensitivity --chunk and optimize --out defects).
Examples per run (default scale):

- mutated packaged configs, ``config check`` then ``simulate --json``: 250 x 2 vehicles
- every leaf of both packaged configs at 9 edge values, not random: 576 + 738 = 1 314
- raw config bytes (garbage, truncations, byte flips, non-UTF-8, BOM, CR line ends, nesting
  3 000 deep, integer literals of up to 6 000 digits): 150
- mutated study files through ``load_study`` and ``study check``: 300; through ``optimize``
  (1 generation, population 4, 2 samples, every mode and algorithm): 60
- mutated run files through ``load_run_file``: 200, plus 60 on its [reproduce] values
- argument lists: config 60, simulate 120, montecarlo 100, sensitivity 60, optimize 100,
  reproduce 60, any words after the program name 60: 560

In all: 1 964 config files, 360 study files, 260 run files and 620 argument lists (560 plus
the 60 optimize runs), about 30 s on the 2-core development machine; then focused
regressions of each defect found.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz_support import (
    BIG_INT,
    check_contract,
    hang_guard,
    mutated,
    node,
    paths,
    run_cli,
    strict_json,
    values,
)
from robust_ascent.config import default_config_text, load_config, parse_config
from robust_ascent.errors import ConfigError
from robust_ascent.optimize import Study, load_study
from robust_ascent.physics.flight import STATUS_NAMES
from robust_ascent.studies.reproduce import Settings, load_run_file, run_file_text

SCALE = max(1, int(os.environ.get("FUZZ_SCALE", "1")))


def fuzz(examples: int) -> Any:
    """Seeded, reproducible, no database; deadline far above any example's few ms (a real
    hang is caught by the alarm of fuzz_support.hang_guard)."""
    return settings(max_examples=examples * SCALE, derandomize=True, database=None,
                    deadline=20_000, print_blob=False,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


ABSURD = 1e10
"""No physical field of a config takes a magnitude this large (masses stop at 1e8 kg, thrust
at 1e9 N, altitudes at 1e9 m): a config that passes with one has accepted nonsense."""


def _numbers(doc: Any) -> list[float]:
    if isinstance(doc, dict):
        return [n for v in doc.values() for n in _numbers(v)]
    if isinstance(doc, list):
        return [n for v in doc for n in _numbers(v)]
    if isinstance(doc, int | float) and not isinstance(doc, bool):
        return [doc]
    return []


def _write_toml(path: Path, doc: dict[str, Any]) -> Path:
    path.write_text(tomli_w.dumps(doc))
    return path


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with the files the fuzzed inputs name: bad aerodynamic tables, configs of
    every kind, studies, run files, a garbage checkpoint, an existing plain file."""
    folder = tmp_path_factory.mktemp("fuzz")
    (folder / "bad.csv").write_text("mach,alpha_deg,cd,cl\n0,0,x,0\n")
    (folder / "empty.csv").write_text("")
    (folder / "nan.csv").write_text("mach,alpha_deg,cd,cl\n0,0,nan,0\n0,5,1,1\n1,0,1,0\n"
                                    "1,5,1,1\n")
    (folder / "good.toml").write_text(default_config_text())
    closed = default_config_text().replace('law = "paper"', 'law = "closed-loop"')
    (folder / "closed.toml").write_text(closed)
    (folder / "invalid.toml").write_text(default_config_text().replace(
        "engine_count = 7", "engine_count = -7"))
    (folder / "garbage.bin").write_bytes(b"\xff\xfe\x00garbage\x80\n[[[")
    (folder / "empty.toml").write_text("")
    (folder / "plain-file").write_text("not a folder\n")
    (folder / "dir").mkdir()
    study = _study_doc()
    del study["constraints"]["min_success_probability"]  # test_chance_constraint_in_a_...
    (folder / "study.toml").write_text(tomli_w.dumps(study))
    (folder / "bad-study.toml").write_text("[algorithm]\npopulation = -3\n")
    config = parse_config(closed)
    (folder / "run-closed.toml").write_text(
        run_file_text(config, Study(), Settings(samples=20, seed=0, quick=True)))
    (folder / "run-bad.toml").write_text("[reproduce]\nsamples = 20\n")
    (folder / "garbage-checkpoint").mkdir()
    (folder / "garbage-checkpoint" / "checkpoint.pkl").write_bytes(b"\x80\x05garbage")
    (folder / "empty-dir").mkdir()
    return folder


@pytest.fixture(scope="module", autouse=True)
def warm(work: Path) -> None:
    """Compile the kernels of every law and command before the timed examples."""
    for argv in (["simulate", "--json"], ["simulate", "--law", "closed-loop", "--json"],
                 ["simulate", "--vehicle", "delta-iii", "--json"],
                 ["montecarlo", "--samples", "2", "--json", "--no-progress"],
                 ["sensitivity", "--samples", "2", "--json", "--no-progress"],
                 ["optimize", "--generations", "1", "--population", "4", "--json",
                  "--no-progress"]):
        with hang_guard(600):
            run_cli(argv)


# ---- configs ---------------------------------------------------------------------------------

PACKAGED = {v: tomllib.loads(default_config_text(v)) for v in ("paper-slv", "delta-iii")}


def _check_config_file(file: Path, doc: dict[str, Any] | None = None) -> None:
    check = run_cli(["config", "check", str(file)])
    check_contract(check)
    if check.code != 0:
        return
    assert check.out.count("\n") == 1 and ": valid;" in check.out, check.describe()
    if doc is not None:
        absurd = [n for n in _numbers(doc) if not math.isfinite(n) or abs(n) > ABSURD]
        assert not absurd, f"accepted absurd values {absurd}\n{tomli_w.dumps(doc)}"
    sim = run_cli(["simulate", "--config", str(file), "--json"])
    check_contract(sim)
    assert sim.code == 0, f"config check passes but simulate refuses\n{sim.describe()}"
    summary = strict_json(sim.out)
    assert summary["status"] in STATUS_NAMES, summary


@pytest.mark.parametrize("vehicle", sorted(PACKAGED))
@fuzz(250)
@given(data=st.data())
def test_fuzzed_configs(vehicle, data, work):
    doc = data.draw(mutated(PACKAGED[vehicle]), label="config")
    _check_config_file(_write_toml(work / "config.toml", doc), doc)


def _raw_config_texts() -> st.SearchStrategy[bytes]:
    text = default_config_text().encode()
    cut = st.integers(0, len(text)).map(lambda n: text[:n])
    flipped = st.tuples(st.integers(0, len(text) - 1), st.binary(min_size=1, max_size=4)).map(
        lambda p: text[:p[0]] + p[1] + text[p[0] + len(p[1]):])
    depth = st.integers(1, 3000)
    return st.one_of(
        st.binary(max_size=200),
        cut,
        flipped,
        depth.map(lambda n: b"x = " + b"[" * n + b"]" * n + b"\n"),
        depth.map(lambda n: b"x = " + b"{a = " * n + b"1" + b"}" * n + b"\n"),
        depth.map(lambda n: b"[" + b".".join([b"a"] * n) + b"]\n"),
        st.integers(1, 6000).map(lambda n: text + b"\n[mission]\nx = " + b"9" * n + b"\n"),
        st.integers(1, 6000).map(lambda n: text.replace(b"engine_count = 7",
                                                        b"engine_count = " + b"9" * n)),
        st.sampled_from([b"\xef\xbb\xbf" + text, text.replace(b"\n", b"\r\n"),
                         text.replace(b"\n", b"\r"), text + b"\x00", b"\xff" + text,
                         text.decode().encode("utf-16"), text.replace(b"=", b"==", 1),
                         text + text]),
    )


@fuzz(150)
@given(raw=_raw_config_texts())
def test_fuzzed_config_bytes(raw, work):
    file = work / "raw.toml"
    file.write_bytes(raw)
    _check_config_file(file)


EDGE_VALUES: list[Any] = [5e-324, 0, -1.0, 1e10, 1e308, BIG_INT, True, "a\nb", []]
"""Each leaf of each packaged config, set to each of these in turn (test_every_field_...)."""


@pytest.mark.parametrize("vehicle", sorted(PACKAGED))
def test_every_field_at_every_edge(vehicle, work):
    """Not random: every leaf of the packaged config set to each edge value, one at a time
    (the denormal 5e-324 found the Isp, thrust and percent defects). A file load_config
    refuses is checked there (main prints that ConfigError as it is: building the parser
    costs more than the rest); one it accepts goes through config check and simulate."""
    base = PACKAGED[vehicle]
    leaves = [p for p in paths(base) if not isinstance(node(base, p), dict | list)]
    for path in leaves:
        for value in EDGE_VALUES:
            doc = copy.deepcopy(base)
            node(doc, path[:-1])[path[-1]] = value
            file = _write_toml(work / "edge.toml", doc)
            try:
                with hang_guard():
                    load_config(file)
            except ConfigError as exc:
                message = str(exc)
                assert message and "\n" not in message and "\r" not in message, repr(message)
                continue
            _check_config_file(file, doc)


def test_absurd_value_check_catches_a_huge_mass():
    """The 'absurd accepted' check of the config fuzz rejects what it should."""
    doc = copy.deepcopy(PACKAGED["paper-slv"])
    doc["vehicle"]["elements"][0]["gross_mass_kg"] = 1e12
    with pytest.raises(ConfigError, match=r"vehicle\.elements\[0\]\.gross_mass_kg"):
        parse_config(tomli_w.dumps(doc))


# ---- study files -----------------------------------------------------------------------------

def _study_doc() -> dict[str, Any]:
    doc = Study().model_dump(mode="json", exclude_none=True)
    doc["bounds"] = {"lower": [100.0, 300.0, 20.0], "upper": [200.0, 400.0, 30.0]}
    doc["constraints"]["min_success_probability"] = 0.5
    return doc


STUDY = _study_doc()


def _study_outcome(file: Path) -> Study | None:
    try:
        with hang_guard():
            study = load_study(file)
    except ConfigError as exc:
        message = str(exc)
        assert "\n" not in message and message, repr(message)
        return None
    assert isinstance(study, Study)
    return study


@pytest.fixture(scope="module")
def study_command() -> bool:
    """Whether ``ascent study check FILE`` exists: fuzzed with the study files where it does."""
    return run_cli(["study", "show"]).code == 0


@fuzz(300)
@given(doc=mutated(STUDY))
def test_fuzzed_studies(doc, work, study_command):
    file = _write_toml(work / "study-fuzz.toml", doc)
    study = _study_outcome(file)
    if study_command:
        outcome = run_cli(["study", "check", str(file)])
        check_contract(outcome)
        assert study is not None or outcome.code == 2, outcome.describe()
    if study is None:
        return
    absurd = [n for n in _numbers(study.model_dump(exclude={"seed"}))
              if not math.isfinite(n) or abs(n) > 1e12]
    assert not absurd, f"accepted absurd values {absurd}\n{tomli_w.dumps(doc)}"


@fuzz(60)
@given(doc=mutated(STUDY), mode=st.sampled_from(["deterministic", "robust", "pareto"]),
       algorithm=st.sampled_from(["ga", "de", "nsga2"]))
def test_fuzzed_studies_through_optimize(doc, mode, algorithm, work):
    if mode == "deterministic" and isinstance(doc.get("constraints"), dict):
        doc["constraints"].pop("min_success_probability", None)  # test_chance_constraint_...
    file = _write_toml(work / "study-cli.toml", doc)
    outcome = run_cli(["optimize", "--study", str(file), "--mode", mode, "--algorithm",
                       algorithm, "--generations", "1", "--population", "4", "--samples", "2",
                       "--json", "--no-progress"])
    check_contract(outcome)
    if outcome.code == 0:
        strict_json(outcome.out)


# ---- run files -------------------------------------------------------------------------------

RUN = tomllib.loads(run_file_text(load_config(), Study(),
                                  Settings(samples=20, seed=0, quick=True)))


def _run_file_outcome(file: Path) -> tuple[Any, ...] | None:
    try:
        with hang_guard():
            loaded = load_run_file(file)
    except ConfigError as exc:
        message = str(exc)
        assert "\n" not in message and message, repr(message)
        return None
    return loaded


@fuzz(200)
@given(doc=mutated(RUN))
def test_fuzzed_run_files(doc, work):
    loaded = _run_file_outcome(_write_toml(work / "run.toml", doc))
    if loaded is not None:
        _config, study, run_settings = loaded
        assert isinstance(study, Study) and isinstance(run_settings, Settings)


@fuzz(60)
@given(key=st.sampled_from(["samples", "seed", "quick"]), value=values)
def test_run_file_settings_are_strict(key, value, work):
    doc = copy.deepcopy(RUN)
    doc["reproduce"][key] = value
    loaded = _run_file_outcome(_write_toml(work / "run-settings.toml", doc))
    if loaded is None:
        return
    valid = {"samples": lambda v: type(v) is int and 2 <= v <= 10_000_000,
             "seed": lambda v: type(v) is int and v >= 0,
             "quick": lambda v: type(v) is bool}[key]
    assert valid(value), f"[reproduce] {key} = {value!r} accepted"
    assert getattr(loaded[2], key) == value


def _run_doc_with(key: str, raw: str) -> str:
    text = run_file_text(load_config(), Study(), Settings(samples=20, seed=0, quick=True))
    old = {"samples": "samples = 20", "seed": "seed = 0", "quick": "quick = true"}[key]
    assert old in text
    return text.replace(old, f"{key} = {raw}", 1)


@pytest.mark.parametrize(("key", "raw"), [
    ("samples", "inf"), ("samples", "-inf"), ("samples", "20.9"),
    ("samples", '"20"'), ("seed", '"7"'), ("seed", "1.5"), ("quick", '"no"'), ("quick", "0"),
    ("samples", "true"),
])
def test_run_file_setting_defects(key, raw, tmp_path):
    file = tmp_path / "run.toml"
    file.write_text(_run_doc_with(key, raw))
    with pytest.raises(ConfigError, match=key):
        load_run_file(file)


# ---- CLI arguments ---------------------------------------------------------------------------

NUMBERS = ["-1", "0", "1", "2", "nan", "inf", "-inf", "", " ", "abc", "1e3", "9" * 40,
           "2.5", "0x10", "1_0", "-0", str(2**63), "1e-300", "1e308"]
DESIGNS = ["150,370,26", "150,370", "150,370,26,1", "160,330,26,-7", "150,27",
           "t1_s=150,theta1_deg=27", "t1_s=150,t1_s=150", "t1_s=150,tf_s=370,theta1_deg=26",
           "nan,370,26", "inf,370,26", "-1,370,26", "370,150,26", "150,150,26",
           "1e308,1e308,1e308", "", ",,", "a,b,c", "t1_s=,tf_s=,theta1_deg=", "=,=",
           "150 ,370, 26", "1_000,370,26", "0,0,0", "150,370,90", "150,370,-90",
           "150,3599,26", "150,1e6,26", "x=1,y=2,z=3"]
ROUND = st.lists(st.sampled_from(["150", "370", "26", "-7", "nan", "", "1e9", "0"]),
                 min_size=0, max_size=5).map(",".join)


def _files(work: Path) -> dict[str, list[str]]:
    f = {name: str(work / name) for name in (
        "good.toml", "closed.toml", "invalid.toml", "garbage.bin", "empty.toml", "plain-file",
        "dir", "missing.toml", "study.toml", "bad-study.toml", "run-closed.toml",
        "run-bad.toml", "garbage-checkpoint", "empty-dir")}
    configs = [f["good.toml"], f["closed.toml"], f["invalid.toml"], f["garbage.bin"],
               f["empty.toml"], f["dir"], f["missing.toml"], "", f["study.toml"]]
    outs = [str(work / "out" / "a"), "", " ", f["plain-file"], "/proc/nonexistent/out",
            str(work / "plain-file" / "below")]
    studies = [f["study.toml"], f["bad-study.toml"], f["garbage.bin"], f["missing.toml"],
               f["good.toml"], f["dir"], ""]
    return {"configs": configs, "outs": outs, "studies": studies,
            "resume": [f["garbage-checkpoint"], f["empty-dir"], f["missing.toml"],
                       f["plain-file"], ""],
            "runs": [f["run-closed.toml"], f["run-bad.toml"], f["garbage.bin"],
                     f["missing.toml"], f["good.toml"], f["dir"]],
            "reproduce_configs": [f["closed.toml"], f["invalid.toml"], f["garbage.bin"],
                                  f["missing.toml"], f["dir"], ""]}


def _flag(name: str, choices: list[str] | st.SearchStrategy[str]) -> st.SearchStrategy:
    strategy = choices if isinstance(choices, st.SearchStrategy) else st.sampled_from(choices)
    return strategy.map(lambda value: [name, value])


def _bare(*names: str) -> st.SearchStrategy:
    return st.sampled_from(names).map(lambda name: [name])


JUNK = st.one_of(
    _bare("--bogus", "-x", "--", "-", "--json=1", "--samples", "--help", "positional",
          "--mode", "--design", "--law=", "--step=-1", "--seed=abc", "--config"),
    # no digits: a stray number after a bare --samples must not start a long run
    # nor control characters: argparse echoes them (test_control_characters_are_escaped)
    st.text(st.characters(exclude_categories=["Nd", "Cs", "Cc"]), max_size=8).map(
        lambda t: [t]),
)


def _common(files: dict[str, list[str]], *, design: bool = True) -> list[st.SearchStrategy]:
    common = [
        _flag("--config", files["configs"]),
        _flag("--vehicle", ["paper-slv", "delta-iii", "nope", "", "PAPER-SLV"]),
        _flag("--law", ["paper", "paper-final-pitch", "linear-tangent", "closed-loop",
                        "bogus", ""]),
        _flag("--out", files["outs"]),
        _bare("--json"),
    ]
    if design:
        common.append(_flag("--design", st.one_of(st.sampled_from(DESIGNS), ROUND)))
    return common


def _batch_flags(files: dict[str, list[str]]) -> list[st.SearchStrategy]:
    return [
        _flag("--seed", NUMBERS),
        _flag("--executor", ["threads", "bogus", "", "Threads"]),
        _flag("--workers", ["-1", "0", "1", "2", "1000000", "abc", "nan"]),
        _flag("--scheduler", ["tcp://127.0.0.1:1", "", "garbage"]),
        _flag("--chunk", ["0", "-1", "1", "3", "abc", "9" * 40]),
        _bare("--no-progress"),
    ]


TINY = {"montecarlo": ["--samples", "2"], "sensitivity": ["--samples", "2"],
        "optimize": ["--generations", "1", "--population", "4", "--samples", "2"]}
"""Put first, so that an argument list that is valid does little work: a fuzzed later
occurrence of the flag takes its place (argparse keeps the last)."""


def _argv_strategy(command: str, files: dict[str, list[str]]) -> st.SearchStrategy:
    small = ["-1", "0", "1", "2", "3", "4", "nan", "", "abc", "9" * 40, "2.0", "1e1"]
    if command == "config":
        return st.one_of(
            st.just(["config", "show"]),
            _flag("--vehicle", ["paper-slv", "delta-iii", "nope", "", "x" * 300]).map(
                lambda a: ["config", "show", *a]),
            st.sampled_from(files["configs"] + files["runs"]).map(
                lambda p: ["config", "check", p]),
            st.lists(st.one_of(JUNK, _bare("show", "check")), max_size=4).map(
                lambda parts: ["config", *[x for p in parts for x in p]]),
        )
    if command == "simulate":
        options = [*_common(files), _flag("--step", [*NUMBERS, "0.001", "60", "61", "1e-9"]),
                   _flag("--outputs", ["all", "staging", "max_g", "", ",", "staging,hold_release",
                                       "x" * 300, "max_q_alpha,,all"])]
    elif command == "montecarlo":
        options = [*_common(files), *_batch_flags(files),
                   _flag("--samples", small), _flag("--sampler", ["mc", "lhs", "sobol", "x"]),
                   _flag("--study", files["studies"]),
                   _flag("--probability", ["0", "1", "0.5", "nan", "-1", "2", "inf", "abc",
                                           "1e-300", "0.99865"]),
                   _flag("--stop-ci-width", ["-1", "0", "nan", "inf", "100", "abc", "1e-300"]),
                   _flag("--outputs", ["all", "staging", "max_g", "", ",", "staging,hold_release",
                                       "x" * 300, "max_q_alpha,,all"]),
                   _flag("--format", ["npz", "parquet", "csv", ""]),
                   _bare("--payload-search")]
    elif command == "sensitivity":
        options = [*_common(files), *_batch_flags(files), _flag("--samples", small)]
    elif command == "optimize":
        options = [*_common(files, design=False),
                   _flag("--mode", ["deterministic", "robust", "pareto", "bogus", ""]),
                   _flag("--algorithm", ["ga", "de", "nsga2", "bogus", ""]),
                   _flag("--generations", small), _flag("--population", small),
                   _flag("--samples", small), _flag("--seed", NUMBERS),
                   _flag("--constraints", ["feasibility", "penalty", "bogus", ""]),
                   _flag("--study", files["studies"]), _flag("--resume", files["resume"]),
                   _bare("--polish", "--no-progress")]
    elif command == "optimal":  # every way through ends in an error before a solve
        options = [_flag("--config", files["configs"]),
                   _flag("--vehicle", ["paper-slv", "delta-iii-gto", "nope", ""]),
                   *(_flag(name, NUMBERS) for name in ("--max-alpha", "--max-q", "--max-q-alpha",
                                                       "--max-axial", "--mass-tolerance")),
                   _flag("--intervals", small),
                   _flag("--speed-frame", ["relative", "inertial", "bogus", ""]),
                   _flag("--out", files["outs"]), _bare("--json", "--no-progress", "--overwrite")]
    else:  # reproduce: every way through ends in an error before the long work starts
        options = [_flag("--config", files["reproduce_configs"]),
                   _flag("--from", files["runs"]),
                   _flag("--samples", ["-1", "0", "1", "2", "20", "abc", "20000000", "9" * 40]),
                   _flag("--seed", NUMBERS), _flag("--out", files["outs"]),
                   _bare("--quick", "--no-progress")]
    parts = st.lists(st.one_of(*options, JUNK), max_size=6)
    return parts.map(lambda ps: [command, *TINY.get(command, []), *[x for p in ps for x in p]])


def _safe_reproduce(argv: list[str], files: dict[str, list[str]]) -> list[str]:
    """reproduce with neither --config nor --from would fly the paper's whole study: give it
    the closed-loop config, which reproduce refuses once the arguments pass (every run file
    of the vocabulary is closed-loop or invalid)."""
    if "--config" not in argv and "--from" not in argv:
        return [*argv, "--config", files["reproduce_configs"][0]]
    return argv


def _safe_optimal(argv: list[str]) -> list[str]:
    """optimal with valid arguments would solve (seconds to minutes): a last --intervals 0,
    which argparse takes over any earlier one, makes every run end in its error first."""
    return [*argv, "--intervals", "0"]


def _value(argv: list[str], flag: str) -> str | None:
    """The value argparse takes for ``flag`` (its last occurrence)."""
    found = None
    for i, word in enumerate(argv[:-1]):
        if word == flag:
            found = argv[i + 1]
    return found


COMMANDS = {"config": 60, "simulate": 120, "montecarlo": 100, "sensitivity": 60,
            "optimize": 100, "reproduce": 60, "optimal": 60}


def _argument_test(command: str) -> Any:
    @fuzz(COMMANDS[command])
    @given(data=st.data())
    def test(data, work, monkeypatch):
        monkeypatch.chdir(work)
        files = _files(work)
        argv = data.draw(_argv_strategy(command, files), label="argv")
        if command == "reproduce":
            argv = _safe_reproduce(argv, files)
        if command == "optimal":
            argv = _safe_optimal(argv)
        outcome = run_cli(argv)
        check_contract(outcome)
        if outcome.code == 0 and "--json" in argv and not {"--help", "-h"} & set(argv):
            strict_json(outcome.out)

    test.__name__ = f"test_fuzzed_{command}_arguments"
    return test


test_fuzzed_config_arguments = _argument_test("config")
test_fuzzed_simulate_arguments = _argument_test("simulate")
test_fuzzed_montecarlo_arguments = _argument_test("montecarlo")
test_fuzzed_sensitivity_arguments = _argument_test("sensitivity")
test_fuzzed_optimize_arguments = _argument_test("optimize")
test_fuzzed_reproduce_arguments = _argument_test("reproduce")
test_fuzzed_optimal_arguments = _argument_test("optimal")

FIRST_WORDS = ["config", "simulate", "--version", "--help", "", "bogus", "-x", "--", "simul",
               "config show", "-h"]


@fuzz(60)
@given(argv=st.tuples(st.sampled_from(FIRST_WORDS), st.lists(
    st.text(st.characters(exclude_categories=["Cs", "Cc"]), max_size=10), max_size=4)))
def test_fuzzed_any_words(argv, work, monkeypatch):
    monkeypatch.chdir(work)
    check_contract(run_cli([argv[0], *argv[1]]))


def test_fuzz_support_finds_paths():
    """The mutation helpers see every leaf of the packaged config (sanity of the fuzzer)."""
    found = paths(PACKAGED["paper-slv"])
    assert ("vehicle", "elements", 1, "thrust_vac_per_engine_n") in found
    assert node(PACKAGED["paper-slv"], ("mission", "target", "altitude_m")) == 200000.0
    assert BIG_INT > 1e308


# ---- regressions: defects the fuzzing found ---------------------------------------------------

def _config_error(text: str) -> str:
    with pytest.raises(ConfigError) as info:
        parse_config(text)
    message = str(info.value)
    assert "\n" not in message and len(message) < 1000, message
    return message


def _with(old: str, new: str, vehicle: str | None = None) -> str:
    text = default_config_text(vehicle)
    assert old in text
    return text.replace(old, new, 1)


def test_a_huge_integer_is_not_echoed_in_full():
    """engine_count of 1864 digits: the message was 1 900 characters of nines."""
    message = _config_error(_with("engine_count = 7", "engine_count = " + "9" * 1864))
    assert "engine_count" in message and "digits" in message and len(message) < 200


def test_a_long_string_is_cut_in_the_message():
    message = _config_error(_with('law = "paper"', 'law = "' + "x" * 300 + '"'))
    assert "guidance.law" in message and "x" * 61 not in message


def test_a_deeply_dotted_table_header_is_one_line():
    """[a.a.a...] 2 000 deep is valid TOML; the check for NaN recursed and raised
    RecursionError out of main()."""
    message = _config_error(default_config_text() + "[" + ".".join(["a"] * 2000) + "]\n")
    assert message.endswith("a: unknown key; this table takes vehicle, mission, guidance, "
                            "attitude, earth, numerics, uncertainty, optimal "
                            "(see `ascent config show`)")


def test_a_non_finite_value_deep_down_is_named():
    message = _config_error("[" + ".".join(["a"] * 2000) + "]\nx = nan\n")
    assert "a.a.a" in message and "nan is not allowed" in message


@pytest.mark.parametrize(("old", "new", "field"), [
    ('name = "paper-slv"', 'name = "a\\nb"', "vehicle.name"),
    ('name = "booster"', 'name = "boost\\ner"', "vehicle.elements[0].name"),
    ('table = "atlas_slv3c"', 'table = "a\\nb"', "vehicle.aerodynamics.table"),
    ('name = "dry mass"', 'name = "dry\\rmass"', "uncertainty.parameters[2].name"),
    ('name = "paper-slv"', 'name = "a\\u2028b"', "vehicle.name"),
])
def test_names_with_a_line_break_are_refused(old, new, field):
    """A name is printed in messages and by config check: 'a\\nb' split them in two lines."""
    message = _config_error(_with(old, new))
    assert f"{field}: must be text on one line" in message


def test_a_key_with_a_line_break_is_escaped():
    message = _config_error('"a\\nb" = 1\n' + default_config_text())
    assert message.startswith("config: a\\nb: unknown key")
    message = _config_error('"a\\nb" = nan\n' + default_config_text())
    assert message.startswith("config: a\\nb: nan is not allowed")


def test_a_config_path_with_a_line_break_is_escaped(tmp_path):
    file = tmp_path / "a\nb.toml"
    file.write_text("[vehicle\n")
    outcome = run_cli(["config", "check", str(file)])
    check_contract(outcome)
    assert outcome.code == 2 and "a\\nb.toml" in outcome.err
    outcome = run_cli(["simulate", "--config", str(tmp_path / "missing\n.toml")])
    check_contract(outcome)
    assert outcome.code == 2


@pytest.mark.parametrize(("old", "new", "field"), [
    ("isp_vac_s = 430.0", "isp_vac_s = 5e-324", "vehicle.elements[0].isp_vac_s"),
    ("isp_vac_s = 430.0", "isp_vac_s = 0.5", "vehicle.elements[0].isp_vac_s"),
    ("percent = 25.0", "percent = 5e-324", "uncertainty.parameters[0].percent"),
])
def test_tiny_physical_values_are_refused(old, new, field):
    """Isp of 5e-324 s made the mass flow infinite (a NaN warning, then an accepted config);
    percent = 5e-324 raised ZeroDivisionError out of main()."""
    assert field in _config_error(_with(old, new))


@pytest.mark.parametrize(("old", "new", "field"), [
    ("thrust_vac_per_engine_n = 110094.0", "thrust_vac_per_engine_n = 1e-300",
     "vehicle.elements[3].thrust_vac_per_engine_n"),
    ('ignition = "separation:first_stage"', "ignition = 1e308", "vehicle.elements[3].ignition"),
    ('separation = "burnout"         # dropped at burnout, t = 75.2 s', "separation = 1e308",
     "vehicle.elements[0].separation"),
])
def test_absurd_event_inputs_of_an_air_lit_stage_are_refused(old, new, field):
    """An air-lit stage is not in the lift-off thrust check: 1e-300 N, or events at 1e308 s,
    passed config check with an overflow warning."""
    assert field in _config_error(_with(old, new, "delta-iii"))


@pytest.mark.parametrize(("table", "key", "value"), [
    ("tolerances", "altitude_m", 5e-324), ("tolerances", "speed_mps", 1e308),
    ("tolerances", "flight_path_angle_deg", 5e-324), ("robust", "k2", 1e308),
    ("robust", "k1", 1e308),
])
def test_absurd_study_values_are_refused(table, key, value, tmp_path):
    """A tolerance of 5e-324 overflowed the normalised violations, k2 = 1e308 the robust
    objective (RuntimeWarnings, then results of inf)."""
    doc = copy.deepcopy(STUDY)
    (doc["constraints"] if table == "tolerances" else doc)[table][key] = value
    file = _write_toml(tmp_path / "study.toml", doc)
    with pytest.raises(ConfigError, match=rf"{table}\.{key}"):
        load_study(file)


def _study_file(tmp_path: Path, text: str) -> str:
    file = tmp_path / "study.toml"
    file.write_text(text)
    return str(file)


def test_chance_constraint_in_a_deterministic_run(tmp_path):
    study = _study_file(tmp_path, "[constraints]\nmin_success_probability = 0.5\n")
    outcome = run_cli(["optimize", "--study", study, "--mode", "deterministic",
                       "--generations", "1", "--population", "4", "--json", "--no-progress"])
    check_contract(outcome)


CONTROL_ARGV = [
    ["simulate", "a\nb"], ["simulate", "--design", "1,2\n3"], ["simulate", "--law", "a\nb"],
    ["montecarlo", "--samples", "2", "--sampler", "a\nb"],
    ["montecarlo", "--samples", "2", "--executor", "a\nb"], ["optimize", "--mode", "a\nb"],
    ["simulate", "--out", "/proc/a\nb"], ["optimize", "--resume", "/tmp/a\nb"],
]


@pytest.mark.parametrize("chunk", ["0", "-1"])
def test_sensitivity_chunk_must_be_positive(chunk):
    outcome = run_cli(["sensitivity", "--samples", "2", "--chunk", chunk, "--no-progress"])
    check_contract(outcome)
    assert outcome.code == 2


def test_optimize_out_that_cannot_be_made(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    outcome = run_cli(["optimize", "--generations", "1", "--population", "4",
                       "--out", "/proc/nonexistent/out", "--no-progress"])
    check_contract(outcome)
    assert outcome.code == 2


@pytest.mark.parametrize("argv", CONTROL_ARGV, ids=lambda a: " ".join(a).replace("\n", "\\n"))
def test_control_characters_are_escaped(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    check_contract(run_cli(argv))


def test_a_vehicle_name_with_a_line_break_is_escaped():
    """--vehicle 'a\\nb' (io.default_config_text)."""
    for argv in (["config", "show", "--vehicle", "a\nb"], ["simulate", "--vehicle", "a\nb"]):
        outcome = run_cli(argv)
        check_contract(outcome)
        assert outcome.code == 2


@pytest.mark.parametrize(("old", "new"), [
    ("engine_count = 7", 'engine_count = "7"'), ("population = 50", 'population = "50"'),
])
def test_run_file_numbers_are_strict(old, new, tmp_path):
    text = run_file_text(load_config(), Study(), Settings(samples=20, seed=0, quick=True))
    assert old in text
    file = tmp_path / "run.toml"
    file.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError):
        load_run_file(file)
