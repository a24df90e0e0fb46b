"""verify.pytest_plugin, run by pytester: items per check, evidence, errors, fixtures.

Every inner run blocks the installed entry point and loads the module by name
(``-p no:hybrid_verify -p verify.pytest_plugin``), so the tests behave the same
whether or not the package is installed (registering the module under both names
would be an error).
"""
import shutil
from pathlib import Path

import pytest

# Imported here, before the in-process runs: pytester restores sys.modules after each
# run, and numpy (which these import) cannot be imported twice in one process.
import hybrid  # noqa: F401
import verify.check  # noqa: F401
import verify.lyapunov  # noqa: F401
import verify.testing  # noqa: F401

pytest_plugins = ["pytester"]

DATA = Path(__file__).parent / "data"
PLUGIN = ("-p", "no:hybrid_verify", "-p", "verify.pytest_plugin")


def copy(pytester, *names, into="automata"):
    folder = pytester.path / into
    folder.mkdir(exist_ok=True)
    for name in names:
        shutil.copy(DATA / name, folder / name)
    return folder


def run(pytester, *args):
    return pytester.runpytest(*PLUGIN, "-p", "no:cacheprovider", *args)


def test_passing_file_gives_one_passing_item_per_check_and_mode(pytester):
    folder = copy(pytester, "plugin_pass.yaml")
    result = run(pytester, "--automata", str(folder), "-v")
    result.assert_outcomes(passed=3)
    result.stdout.fnmatch_lines([
        "*plugin_pass.yaml::lyapunov[[]q[]] PASSED*",
        "*plugin_pass.yaml::mlf[[]q[]] PASSED*",
        "*plugin_pass.yaml::zeno PASSED*",
    ])
    assert result.ret == 0


def test_failing_file_shows_the_evidence_not_a_traceback(pytester):
    folder = copy(pytester, "plugin_fail.yaml")
    result = run(pytester, "--automata", str(folder))
    result.assert_outcomes(failed=2)
    out = result.stdout.str()
    # the lyapunov counterexample, and how to reproduce it
    result.stdout.fnmatch_lines([
        "*plugin_fail.yaml::lyapunov[[]q[]]*",
        "lyapunov q: falsified*counterexample x=*",
        "*verify check *plugin_fail.yaml --only lyapunov",
    ])
    # the MLF violation with its seed and the replay commands
    result.stdout.fnmatch_lines([
        "mlf q: fail*first: seed 0*",
        "*replay*verify simulate *plugin_fail.yaml --seed 0 --horizon 3",
        "*verify plot *plugin_fail.yaml --seed 0 --horizon 3",
    ])
    assert "Traceback" not in out and "pytest_plugin.py" not in out
    assert result.ret == 1


def test_broken_file_is_a_collection_error_naming_file_and_line(pytester):
    folder = copy(pytester, "plugin_broken.yaml", "plugin_pass.yaml")
    result = run(pytester, "--automata", str(folder), "--continue-on-collection-errors")
    result.assert_outcomes(passed=3, errors=1)
    result.stdout.fnmatch_lines([
        "*ERROR collecting*plugin_broken.yaml*",
        "*plugin_broken.yaml:7:5: modes.q.flow: the flow of mode 'q' is missing y*",
    ])
    assert "Traceback" not in result.stdout.str()


def test_undecided_check_is_skipped_with_its_reason_or_as_asked(pytester):
    folder = copy(pytester, "plugin_unknown.yaml")
    result = run(pytester, "--automata", str(folder), "-rs")
    result.assert_outcomes(skipped=1)
    result.stdout.fnmatch_lines(["SKIPPED [[]1[]] *plugin_unknown.yaml:*: zeno: unknown "
                                 "-- undecided*"])
    run(pytester, "--automata", str(folder),
        "--automata-unknown=xfail").assert_outcomes(xfailed=1)
    strict = run(pytester, "--automata", str(folder), "--automata-unknown=fail")
    strict.assert_outcomes(failed=1)
    strict.stdout.fnmatch_lines(["zeno: unknown*", "*stopped with status max_jumps*"])


def test_only_yaml_files_with_checks_under_the_paths_are_collected(pytester):
    folder = copy(pytester, "plugin_pass.yaml")
    (folder / "no_checks.yaml").write_text(
        "name: plain\nstate: [x]\nmodes:\n  q:\n    flow: {x: -x}\n"
        "initial: {mode: q, state: {x: 1}}\n")
    (folder / "config.yml").write_text("jobs: [a, b]\n")      # not an automaton at all
    (folder / "notes.txt").write_text("checks: none\n")
    other = copy(pytester, "plugin_fail.yaml", into="elsewhere")
    assert other.exists()
    result = run(pytester, "--automata", str(folder), "--collect-only", "-q")
    result.stdout.fnmatch_lines(["automata/plugin_pass.yaml::lyapunov[[]q[]]",
                                 "automata/plugin_pass.yaml::mlf[[]q[]]",
                                 "automata/plugin_pass.yaml::zeno", "*3 tests collected*"])
    assert "plugin_fail" not in result.stdout.str()
    # A single file; --automata repeated; -k selects a check.
    result = run(pytester, "--automata", str(folder / "plugin_pass.yaml"), "--automata",
                 str(other), "--collect-only", "-q")
    result.stdout.fnmatch_lines(["*5 tests collected*"])
    run(pytester, "--automata", str(folder), "-k", "zeno").assert_outcomes(passed=1)


def test_without_the_option_the_plugin_collects_nothing(pytester):
    copy(pytester, "plugin_fail.yaml", "plugin_broken.yaml")
    pytester.makepyfile(test_plain="def test_ok():\n    assert True\n")
    result = run(pytester)
    result.assert_outcomes(passed=1)
    assert ".yaml" not in result.stdout.str()


def test_a_missing_path_is_a_usage_error(pytester):
    result = run(pytester, "--automata", "no/such/dir")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*--automata no/such/dir: no such file or directory*"])


def test_marker_and_fixtures_load_an_automaton_by_path(pytester):
    copy(pytester, "plugin_pass.yaml", into=".")
    pytester.makepyfile(test_fixtures='''
        import pytest
        from hybrid import CompiledAutomaton, HybridAutomaton, simulate

        @pytest.mark.automaton("plugin_pass.yaml")
        def test_loaded(automaton, compiled_automaton):
            assert isinstance(automaton, HybridAutomaton)
            assert isinstance(compiled_automaton, CompiledAutomaton)
            assert compiled_automaton.automaton is automaton
            assert automaton.name == "plugin-pass"
            assert simulate(compiled_automaton, horizon=1).status[0].value == "horizon"

        @pytest.mark.automaton("plugin_pass.yaml", overrides={"_": 1})
        def test_bad_override(automaton):
            pass

        @pytest.mark.parametrize("automaton", ["plugin_pass.yaml"], indirect=True)
        def test_indirect(automaton):
            assert automaton.state == ("x", "y")

        def test_needs_the_marker(automaton):
            pass
    ''')
    result = run(pytester)
    result.assert_outcomes(passed=2, errors=2)        # fixture failures: setup errors
    result.stdout.fnmatch_lines(["*no parameter named '_'*",
                                 "*needs @pytest.mark.automaton*"])


def test_multi_mode_mlf_items_report_their_own_mode(pytester):
    folder = pytester.path / "automata"
    folder.mkdir()
    # Mode b's V rises along its flow (x' = x); mode a's V decreases.
    (folder / "two.yaml").write_text(
        "name: two\nstate: [x]\n"
        "modes:\n  a:\n    flow: {x: -x}\n    lyapunov: x**2\n"
        "  b:\n    flow: {x: x}\n    lyapunov: x**2\n"
        "transitions:\n  - {from: a, to: b, when: t >= 1}\n"
        "initial: {mode: a, state: {x: 1}}\nsimulation: {horizon: 2}\n"
        "checks:\n  mlf: {}\n")
    result = run(pytester, "--automata", str(folder), "-v")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(["*two.yaml::mlf[[]a[]] PASSED*",
                                 "*two.yaml::mlf[[]b[]] FAILED*",
                                 # V-dot = 2 x**2 > 0 at the switch into b, certified
                                 "mlf b: fail -- the nominal run: V_b' = grad V . f = "
                                 "0.27067* > 0 at t=1 s*",
                                 "*verify simulate *two.yaml --horizon 2"])
