"""The command line: the shapes job, its errors, and ``python -m rotchain``."""

import subprocess
import sys

from rotchain.cli import main


def test_shapes_prints_a_table_and_writes_a_figure(tmp_path, capsys):
    out = tmp_path / "figs" / "shapes.png"
    assert main(["shapes", "--modes", "3", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "crossings" in text and "omega[rad/s]" in text
    rows = [line.split() for line in text.splitlines() if line.strip()[:1].isdigit()]
    assert [int(r[0]) for r in rows] == [0, 1, 2]
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_option_is_a_clear_error(tmp_path, capsys):
    assert main(["shapes", "--c", "1.5", "-o", str(tmp_path / "x.png")]) == 2
    assert "c = 1.5 is outside its allowed range (0, 1)" in capsys.readouterr().err


def test_python_dash_m(tmp_path):
    r = subprocess.run([sys.executable, "-m", "rotchain", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("rotchain ")
