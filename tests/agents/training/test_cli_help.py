"""Every option of the command-line tools says what it does and, where it has one, its default."""

from __future__ import annotations

import argparse

import pytest

from agents.training import cli, tune


def _leaderboard_parser():
    from leaderboard.cli import _run_parser

    return _run_parser()


@pytest.mark.parametrize("make_parser", [cli._parser, tune._parser, _leaderboard_parser])
def test_every_option_has_help_and_shows_its_default(make_parser):
    parser = make_parser()
    text = parser.format_help()
    assert "``" not in text
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, action.option_strings
        if action.default not in (None, False, []) and action.default is not argparse.SUPPRESS:
            assert "default" in parser._get_formatter()._get_help_string(action), action.option_strings
