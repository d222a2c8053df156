"""Nothing half-done is ever shown: files are renamed into place whole, the report lists finished notebooks only,
and an interrupted `reproduce` says in one line how to resume."""

from __future__ import annotations

import argparse

import nbformat
import pytest

from rivernav import atomic
from rivernav.study import reproduce


def _args(out, **kw):
    return argparse.Namespace(**{"profile": "quick", "out": str(out), "only": ["00_quickstart"], "force": False,
                                 "scheduler": None, "jobs": 2, **kw})


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "table.csv"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic.atomic_path(target) as tmp:
        tmp.write_text("half of the new")
        raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]
    atomic.write_text(target, "new")
    assert target.read_text() == "new" and len(list(tmp_path.iterdir())) == 1


def test_a_figure_whose_save_fails_leaves_no_file(tmp_path):
    from rivernav.report import save_figure

    class Broken:
        def savefig(self, path, **kw):
            open(path, "wb").write(b"\x89PNG half")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        save_figure(Broken(), "fig", tmp_path)
    assert list(tmp_path.iterdir()) == []


def _executed(out, stem, done: bool, figure: bool = True):
    """A tiny executed notebook in out/notebooks (with its `.done` if `done`) and a figure in its report folder."""
    folder = out / "notebooks"
    folder.mkdir(parents=True, exist_ok=True)
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1")]), folder / f"{stem}.ipynb")
    if done:
        (folder / f"{stem}.done").write_text("key")
    if figure:
        (out / "report" / stem).mkdir(parents=True, exist_ok=True)
        (out / "report" / stem / "episode.png").write_bytes(b"png")


def test_the_report_lists_only_the_notebooks_that_finished(tmp_path):
    """Ctrl-C during 08 (no .done), then 00 finishes into the same --out: 08 and its figure are not in the index."""
    _executed(tmp_path, "00_quickstart", done=True)
    _executed(tmp_path, "08_hybrid_navigation", done=False)
    index = reproduce.export_html(tmp_path, {}).read_text()
    assert "00_quickstart.html" in index and "00_quickstart/episode.png" in index
    assert "08_hybrid" not in index
    assert not (tmp_path / "report" / "html" / "08_hybrid_navigation.html").exists()


def test_a_notebook_runs_into_a_partial_name_and_is_renamed_only_when_it_finished(tmp_path, monkeypatch):
    written = []

    def execute(notebook, output, parameters):
        written.append(output.name)
        output.write_text("{}")

    monkeypatch.setattr(reproduce, "execute", execute)
    notebook = reproduce.NOTEBOOKS / "00_quickstart.ipynb"
    assert reproduce.run_notebook(notebook, tmp_path, {}, force=False)[0] == "ran"
    assert written == [".00_quickstart.partial.ipynb"]
    assert sorted(p.name for p in (tmp_path / "notebooks").iterdir()) == ["00_quickstart.done", "00_quickstart.ipynb"]

    def interrupted(notebook, output, parameters):
        output.write_text("{half")
        raise KeyboardInterrupt

    monkeypatch.setattr(reproduce, "execute", interrupted)
    with pytest.raises(KeyboardInterrupt):
        reproduce.run_notebook(notebook, tmp_path, {}, force=True)
    assert not (tmp_path / "notebooks" / "00_quickstart.done").exists()  # so the report no longer lists it
    assert reproduce.finished(tmp_path) == []


def test_ctrl_c_in_reproduce_is_one_line_with_the_resume_command(tmp_path, monkeypatch, capsys):
    def stop(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(reproduce, "run_notebook", stop)
    code = reproduce.run(_args(tmp_path, jobs=1))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 130 and len(err) == 1 and "Traceback" not in err[0]
    assert f"resume with `python -m rivernav reproduce --profile quick --out {tmp_path} --only 00_quickstart " \
           f"--jobs 1`" in err[0]
    assert not (tmp_path / "report").exists()  # no index of a run that did not finish


def test_an_animation_is_saved_whole_under_its_name(tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    from rivernav.report import save_animation

    fig, ax = plt.subplots(figsize=(1, 1))
    (line,) = ax.plot([0, 1], [0, 1])
    anim = FuncAnimation(fig, lambda i: (line.set_ydata([0, i]), line)[1:], frames=2)
    path = save_animation(anim, "episode", tmp_path / "08")
    plt.close(fig)
    assert path == tmp_path / "08" / "episode.gif" and path.read_bytes()[:3] == b"GIF"
    assert [p.name for p in path.parent.iterdir()] == ["episode.gif"]
    assert save_animation(anim, "episode", "") is None  # no report folder: shown, not saved
