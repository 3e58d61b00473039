"""Every option of the agents' command-line tools says what it does and, where it has one, its default."""

from __future__ import annotations

import argparse

import pytest

from agents.training import cli, tune


@pytest.mark.parametrize("module", [cli, tune])
def test_every_option_has_help_and_shows_its_default(module):
    parser = module._parser()
    text = parser.format_help()
    assert "``" not in text
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, action.option_strings
        if action.default not in (None, False) and action.default is not argparse.SUPPRESS:
            assert "default" in parser._get_formatter()._get_help_string(action), action.option_strings
