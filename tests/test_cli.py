"""The command line: verb table, help, one-line errors with exit status 2."""

from __future__ import annotations

import importlib

import pytest

from aim_mav.cli import VERBS, main


def test_help_lists_every_verb(capsys) -> None:
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for verb in VERBS:
        assert verb in out


def test_no_arguments_prints_help_and_fails(capsys) -> None:
    assert main([]) == 2
    assert "verbs:" in capsys.readouterr().out


def test_unknown_verb_exits_2(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["fly-me-to-the-moon"])
    assert exc.value.code == 2
    assert "unknown verb 'fly-me-to-the-moon'" in capsys.readouterr().err


def test_config_error_is_one_line_exit_2(tmp_path, capsys) -> None:
    bad = tmp_path / "scenario.yaml"
    bad.write_text("drone: [1, 2\n")
    assert main(["simulate", str(bad), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ConfigError" in err[0] and "not valid YAML" in err[0]


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_every_registered_verb_module_exists(verb) -> None:
    """Each verb's module imports and has the two functions the CLI calls."""
    module = importlib.import_module(VERBS[verb][0])
    assert callable(module.add_arguments) and callable(module.run)
