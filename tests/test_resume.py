"""dfgym eval --out writes each episode as it finishes; --resume after a SIGKILL loses and
duplicates nothing: the final files equal an uninterrupted run's."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from dfgym.__main__ import main

RUN = ["eval", "--env", "PlanarReach-v1", "--policy", "pd", "--episodes", "6", "--max-steps", "4000", "--jobs", "1",
       "--no-progress"]
REPRODUCIBLE = ("episodes.csv", "aggregate.csv", "results.json")


def test_sigkill_then_resume_gives_the_uninterrupted_files(tmp_path):
    assert main([*RUN, "--out", str(tmp_path / "whole")]) == 0
    out = tmp_path / "killed"
    # cwd: not the checkout, whose dfgym/ would shadow the installed package
    process = subprocess.Popen([sys.executable, "-m", "dfgym", *RUN, "--out", str(out)], cwd=tmp_path,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while len(list((out / "episodes").glob("*.npz"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    kept = len(list((out / "episodes").glob("*.npz")))
    assert 2 <= kept < 6, kept  # killed halfway
    assert not (out / "episodes.csv").exists()
    assert main([*RUN, "--out", str(out), "--resume"]) == 0
    assert len(list((out / "episodes").glob("*.npz"))) == 6
    for name in REPRODUCIBLE:
        assert (out / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name


def test_a_directory_of_another_run_is_refused(tmp_path, capsys):
    out = str(tmp_path / "run")

    def short(max_steps: int) -> list[str]:
        return ["eval", "--env", "PlanarReach-v1", "--policy", "pd", "--seeds", "0", "--max-steps", str(max_steps),
                "--jobs", "1", "--no-progress", "--out", out]

    assert main(short(20)) == 0
    for args, message in ((short(20), "pass --resume"), ([*short(30), "--resume"], "written with other options")):
        with pytest.raises(SystemExit) as exit_info:
            main(args)
        assert exit_info.value.code == 2 and message in capsys.readouterr().err
    assert main([*short(20), "--resume"]) == 0  # the same options: nothing left to run
    with pytest.raises(SystemExit):
        main(["eval", "--env", "PlanarReach-v1", "--policy", "pd", "--resume"])
    assert "--resume needs --out" in capsys.readouterr().err
