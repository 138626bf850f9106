"""Progress on stderr (output/progress.py): a tqdm bar on a terminal, a line every 5%
elsewhere (a log), nothing with --quiet; and a kinetics run reports through it."""

import io

from energymin.output.progress import Progress


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_log_gets_a_line_every_five_percent_with_the_time_left():
    log = io.StringIO()
    bar = Progress(40, stream=log, unit="step", label="wt_bud")
    for k in range(40):
        bar.update(z_max=f"{k:.1f} nm")
    bar.close()
    lines = log.getvalue().splitlines()
    assert len(lines) == 20  # 40 steps, one line per 2 steps (5%)
    assert "\r" not in log.getvalue()
    assert lines[0].startswith("wt_bud: 2/40 steps (  5%)") and "left" in lines[0]
    assert lines[-1].startswith("wt_bud: 40/40 steps (100%)") and "0:00 left" in lines[-1]
    assert "z_max 39.0 nm" in lines[-1]


def test_a_resumed_run_counts_from_where_it_was():
    log = io.StringIO()
    bar = Progress(100, stream=log, initial=50, every=0.1)
    for _ in range(50):
        bar.update()
    lines = log.getvalue().splitlines()
    assert [ln.split()[0] for ln in lines] == [f"{k}/100" for k in range(60, 101, 10)]


def test_a_terminal_gets_a_bar_with_an_eta():
    term = _Terminal()
    bar = Progress(10, stream=term, unit="point")
    for _ in range(10):
        bar.update(failed=0)
    bar.close()
    out = term.getvalue()
    assert "\r" in out and "10/10" in out and "point" in out and "failed=0" not in out  # tqdm's own format
    assert "failed 0" in out


def test_a_run_resumed_on_a_five_percent_mark_prints_the_next_mark_only():
    log = io.StringIO()
    bar = Progress(100, stream=log, initial=15)
    for _ in range(10):
        bar.update()
    assert [ln.split()[0] for ln in log.getvalue().splitlines()] == ["20/100", "25/100"]


def test_quiet_and_empty_show_nothing():
    for bar, stream in ((Progress(10, enabled=False, stream=(s := io.StringIO())), s),
                        (Progress(0, stream=(s2 := _Terminal())), s2)):
        for _ in range(10):
            bar.update()
        bar.close()
        assert stream.getvalue() == ""


def test_a_kinetics_run_reports_its_steps_in_a_log(tmp_path, capsys):
    from energymin.app.simulate import simulate
    from energymin.scene import scene_from_dict

    scene = scene_from_dict({
        "name": "k", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
        "mesh": {"nodes": 30}, "curvature": {"value": 0.004, "area": 50265.0},
        "linkers": {"stiffness": 0.05, "density": 1e-5, "zeta": 0.1},
        "time": {"duration": 80.0, "step": 20.0},
    })
    simulate(scene, tmp_path / "work", progress=True)
    err = capsys.readouterr().err.splitlines()
    steps = [ln for ln in err if "steps (" in ln]
    assert steps and steps[-1].startswith("k: 4/4 steps (100%)"), err
