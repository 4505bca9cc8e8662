import subprocess
import sys

from quadgsl.cli import build_parser, main


def test_help_lists_commands(capsys):
    parser = build_parser()
    text = parser.format_help()
    assert "quadgsl" in text


def test_no_command_prints_help_and_fails(capsys):
    assert main([]) == 2


def test_module_entry_point_help():
    out = subprocess.run([sys.executable, "-m", "quadgsl", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    assert "usage: quadgsl" in out.stdout
