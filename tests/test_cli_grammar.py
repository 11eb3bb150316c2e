"""The one grammar of every subcommand (version, examples, shown defaults,
hyphenated flags, the scenario by file or name, the shipped list) and the
bad input every command refuses with exit code 2, naming the field or flag
and writing nothing."""

import argparse
import re
import subprocess
import sys

import pytest

from drake_quad.cli import COMMANDS, build_parser, main
from drake_quad.cli.kinds import KINDS, catalogue, kinds_of
from drake_quad.scenario.catalog import scenario_file, scenario_names
from drake_quad.scenario.loading import read_scenario_file, yaml_load


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions
                  if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_version_names_the_package_and_drake(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert re.fullmatch(r"drake-quad \S+ \(drake \S+\)\n", out), out


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_subcommand_shows_examples_defaults_and_hyphens(name):
    sub = _subparsers()[name]
    text = sub.format_help()
    assert "examples:\n  drake-quad " + name in text, name
    for action in sub._actions:
        if action.help == argparse.SUPPRESS:
            continue
        for flag in action.option_strings:
            assert "_" not in flag, f"{name} {flag}: flags are hyphenated"
        if action.option_strings and action.nargs != 0 \
                and action.dest != "help":
            assert "default" in (sub._get_formatter()._get_help_string(action)
                                 or ""), f"{name} {action.option_strings}"
    outs = [a for a in sub._actions if "--out" in a.option_strings]
    if outs:
        assert outs[0].help.startswith("folder the outputs are written to")


def test_scenarios_lists_every_shipped_file_by_kind():
    rows = catalogue()
    assert sorted(name for _, name, _ in rows) == scenario_names()
    kinds = {name: kind for kind, name, _ in rows}
    assert "unknown" not in kinds.values()
    assert kinds["adrc_plant_b_wind"] == "closed-loop"
    assert kinds["mission_transit"] == "mission"
    assert kinds["mc_mission_faults"] == "montecarlo"
    assert kinds["trajopt_full"] == "trajopt"
    assert kinds["trajopt_transit"] == "transit"
    assert kinds["tune_altitude_adrc"] == "tune"
    assert all(text for _, _, text in rows)
    r = subprocess.run([sys.executable, "-m", "drake_quad.cli", "scenarios"],
                       capture_output=True, text=True, check=True)
    for kind, (command, _) in KINDS.items():
        assert f"\n{kind}: " in r.stdout and command in r.stdout


def test_a_shipped_scenario_is_found_by_name_by_file_and_by_its_old_path():
    path = scenario_file("mission")
    assert scenario_file("mission.yaml") == path
    a = read_scenario_file("mission")
    assert a == read_scenario_file(str(path)) == \
        read_scenario_file("diagrams/mission.yaml")
    assert a["survey_points"] == [[15.0, 20.0]]


def test_yaml_exponents_without_sign_or_dot_are_numbers():
    assert yaml_load("{a: 1.0e9, b: 1e-3, c: -.5, d: 3, e: x1e3}") == \
        {"a": 1.0e9, "b": 1e-3, "c": -0.5, "d": 3, "e": "x1e3"}


def _bad(capsys, argv, out):
    rc = main(argv + ["--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert not out.exists(), f"{argv}: wrote {out}"
    return err


@pytest.mark.parametrize("command", ["simulate", "mission", "montecarlo",
                                     "trajopt", "tune"])
@pytest.mark.parametrize("text", ["", "# only a comment\n\n"])
def test_an_empty_or_comment_only_file_is_refused(tmp_path, capsys, command,
                                                  text):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    err = _bad(capsys, [command, str(f)], tmp_path / "out")
    assert "holds no fields" in err and "s.yaml" in err


@pytest.mark.parametrize("command", ["simulate", "mission", "montecarlo",
                                     "trajopt", "tune"])
def test_a_folder_given_as_the_scenario_is_refused(tmp_path, capsys, command):
    err = _bad(capsys, [command, str(tmp_path)], tmp_path / "out")
    assert "is a folder, not a scenario file" in err


@pytest.mark.parametrize("command, kind, name, reader", [
    ("simulate", "closed-loop", "mission", "drake-quad mission"),
    ("mission", "mission", "adrc_landing", "drake-quad simulate"),
    ("montecarlo", "montecarlo", "trajopt_full", "drake-quad trajopt"),
    ("trajopt", "trajopt", "mc_mission_faults", "drake-quad montecarlo"),
    ("trajopt", "trajopt", "trajopt_transit", "drake-quad trajopt --transit"),
    ("tune", "tune", "mission_spread", "drake-quad mission"),
])
def test_a_file_of_another_kind_names_the_command_that_reads_it(
        tmp_path, capsys, command, kind, name, reader):
    err = _bad(capsys, [command, name], tmp_path / "out")
    assert f"read by `{reader}`" in err and f"not a {kind} file" in err
    assert kinds_of(yaml_load(scenario_file(name).read_text())) != [kind]


def test_an_exponent_float_is_read_as_a_number(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("duration: 1.0e9\n")
    err = _bad(capsys, ["simulate", str(f)], tmp_path / "out")
    assert "scenario.duration = 1000000000.0" in err and "number" not in err
    f.write_text("duration: 0.5e0\n")
    from drake_quad.experiments import load_scenario
    assert load_scenario(f).duration == 0.5


def test_errors_name_the_flag_the_user_typed(tmp_path, capsys):
    err = _bad(capsys, ["calibrate", "--views", "0"], tmp_path / "out")
    assert "--views" in err and "n_views" not in err
    err = _bad(capsys, ["tune", "tune_altitude_adrc", "--max-iterations",
                        "0"], tmp_path / "out")
    assert "--max-iterations = 0" in err
    err = _bad(capsys, ["mission", "--seed", "-1"], tmp_path / "out")
    assert "--seed = -1" in err
    err = _bad(capsys, ["vision-campaign", "--frames", "0"], tmp_path / "out")
    assert "--frames" in err and "frames_per_altitude" not in err


def test_no_error_doubles_its_prefix(tmp_path, capsys):
    err = _bad(capsys, ["trajopt", "trajopt_altitude", "--scenario-text",
                        "{num_segments: 0}"], tmp_path / "out")
    assert err.startswith("drake-quad trajopt: error: trajopt.num_segments")
    assert "trajopt: trajopt" not in err


def test_the_old_underscore_flag_is_still_accepted(tmp_path, capsys):
    err = _bad(capsys, ["simulate", "adrc_plant_a", "--scenario_text",
                        "{duration: 0}"], tmp_path / "out")
    assert "scenario.duration = 0" in err
