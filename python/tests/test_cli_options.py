"""Every option of every CLI command that the package mirrors has its keyword argument:
the options listed by `crackdamp <command> --help` against the Python signatures
(`--max-cycles` → `max_cycles`, `--lambda` → `lambda_`). A new CLI option without its
keyword fails here."""

import inspect
import re

import pytest

import crackdamp as cd

# Options with no keyword, and why: the output format or destination of the CLI (Python
# returns objects; `CrackSet.to_csv` writes a generated set), or its terminal progress bar.
NO_KEYWORD = {
    "*": {"json": "Python returns result objects", "help": "clap's help"},
    "generate": {"output": "generate returns a CrackSet (write it with .to_csv)"},
    "study": {"quiet": "the package shows no progress bar"},
}

COMMANDS = ["generate", "stiffness", "elastic", "uncoupled", "cycle", "shakedown", "study"]


def long_options(cli, command):
    p = cli(command, "--help")
    assert p.returncode == 0, p.stderr
    return re.findall(r"^\s+(?:-\w, )?--([a-z0-9-]+)", p.stdout, re.M)


def keyword(option):
    return "lambda_" if option == "lambda" else option.replace("-", "_")


@pytest.mark.parametrize("command", COMMANDS)
def test_every_cli_option_has_its_keyword(cli, command):
    params = inspect.signature(getattr(cd, command)).parameters
    options = long_options(cli, command)
    assert "json" in options  # the parse found the option list
    skip = {**NO_KEYWORD["*"], **NO_KEYWORD.get(command, {})}
    missing = [o for o in options if o not in skip and keyword(o) not in params]
    assert not missing, f"{command}: CLI options without a keyword: {missing}"
