"""The builder and replay panels in a real workbench, without a browser.

The panels are driven through the same methods their buttons call; the planner, the
viser server and the recordings are real.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from hcsp.record import load_run
from hcsp.record.recorder import RunInfo, RunRecorder
from hcsp.scene import load_scene, read_scene_data
from tests.app.conftest import REPO, SCENES, WorkbenchFactory

GATES = SCENES / "gates_3.yaml"


def wait_until(check, *, timeout: float = 30.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def test_saving_stays_in_the_project_unless_allowed(workbench: WorkbenchFactory,
                                                    tmp_path: Path) -> None:
    project = tmp_path / "project"
    project.mkdir()
    bench = workbench(GATES, project_dir=project)
    assert bench.builder.save_to(str(tmp_path / "out.yaml")) is None
    assert "outside the project folder" in bench.notices[-1]
    assert not (tmp_path / "out.yaml").exists()
    saved = bench.builder.save_to("mine.yaml")
    assert saved == (project / "mine.yaml").resolve()
    assert read_scene_data(saved) == read_scene_data(GATES)
    assert bench.controls.scene.value == "mine.yaml"  # the Scene dropdown knows it
    anywhere = workbench(GATES, project_dir=project, allow_save_anywhere=True)
    assert anywhere.builder.save_to(str(tmp_path / "out.yaml")) == tmp_path / "out.yaml"


def test_saving_elsewhere_rebases_the_pddl_files_it_names(workbench: WorkbenchFactory,
                                                           tmp_path: Path) -> None:
    import shutil

    here, there = tmp_path / "a", tmp_path / "b" / "deeper"
    here.mkdir()
    there.mkdir(parents=True)
    for f in SCENES.glob("table_rearrangement*"):
        shutil.copy(f, here / f.name)
    bench = workbench(here / "table_rearrangement.yaml", project_dir=tmp_path)
    saved = bench.builder.save_to("b/deeper/moved.yaml")
    assert saved == (there / "moved.yaml").resolve()
    params = read_scene_data(saved)["hierarchy"]["params"]
    assert params["domain"] == "../../a/table_rearrangement_domain.pddl"
    assert params["problem"] == "../../a/table_rearrangement_problem.pddl"
    moved = load_scene(saved)  # it loads from its new folder: the PDDL is found
    assert moved.data["hierarchy"]["params"]["domain"] == params["domain"]
    # the builder now edits relative to the new file: saving beside it changes nothing,
    # and saving back next to the PDDL files gives the plain names again
    assert bench.builder.draft.hierarchy.root.params["domain"] == params["domain"]
    again = bench.builder.save_to("b/deeper/moved_again.yaml")
    assert read_scene_data(again)["hierarchy"]["params"] == params
    back = bench.builder.save_to("a/back.yaml")
    assert read_scene_data(back) == read_scene_data(here / "table_rearrangement.yaml")


def test_loading_a_broken_file_changes_nothing(workbench: WorkbenchFactory,
                                               tmp_path: Path) -> None:
    bench = workbench(GATES, project_dir=tmp_path)
    bad = tmp_path / "bad.yaml"
    bad.write_text(GATES.read_text().replace("  name: move", "  name: move\n    speed: 3"))
    scene, draft = bench.session.scene, bench.builder.draft.to_data()
    assert not bench.builder.load_from("bad.yaml")
    assert bench.notices[-1] == (f"{bad.resolve()}: hierarchy.child.speed: unknown key 'speed' "
                                 "(allowed: name, params, type)")
    assert bench.session.scene is scene and bench.builder.draft.to_data() == draft
    assert bench.builder.load_from(str(SCENES / "gates_8.yaml").replace(str(REPO), "..")) \
        is False  # outside the project (tmp_path)
    assert "outside the project folder" in bench.notices[-1]


def test_the_scene_dropdown_reloads_the_builder(workbench: WorkbenchFactory) -> None:
    bench = workbench(GATES)
    bench.builder._edit(lambda: bench.builder.draft.hierarchy.rename(
        bench.builder.draft.hierarchy.root.uid, "cross"))
    assert bench.session.scene.normalized["hierarchy"]["name"] == "cross"
    assert bench.apply_settings(scene="gates_8.yaml") is None
    assert bench.builder.draft.to_data() == read_scene_data(SCENES / "gates_8.yaml")


def test_switching_scene_with_unsaved_edits_asks_first(workbench: WorkbenchFactory,
                                                        tmp_path: Path) -> None:
    from types import SimpleNamespace

    bench = workbench(GATES, project_dir=tmp_path)
    builder, dropdown = bench.builder, bench.controls.scene
    switch = bench._setting_changed("scene")  # what the Scene dropdown calls

    def choose(label: str) -> None:
        dropdown.value = label
        switch(SimpleNamespace(client=object(), target=SimpleNamespace(value=label)))

    assert not builder.unsaved
    builder._edit(lambda: builder.draft.hierarchy.rename(builder.draft.hierarchy.root.uid,
                                                         "cross"))
    assert builder.unsaved
    choose("gates_8.yaml")  # asked, nothing switched yet
    assert builder.discard.pending and bench.session.settings.scene_path == GATES
    builder.discard.answer(False)  # keep editing: the dropdown goes back, the edit stays
    assert not builder.discard.pending and dropdown.value == "gates_3.yaml"
    assert builder.draft.hierarchy.root.name == "cross" and bench.session.settings.scene_path \
        == GATES
    choose("gates_8.yaml")
    builder.discard.answer(True)  # discard: the other scene, in the planner and the builder
    assert bench.session.settings.scene_path == SCENES / "gates_8.yaml"
    assert builder.draft.to_data() == read_scene_data(SCENES / "gates_8.yaml")
    assert not builder.unsaved
    choose("gates_3.yaml")  # nothing unsaved: switched at once
    assert not builder.discard.pending and bench.session.settings.scene_path == GATES
    builder._edit(lambda: builder.draft.hierarchy.rename(builder.draft.hierarchy.root.uid,
                                                         "saved"))
    assert builder.save_to("mine.yaml") is not None and not builder.unsaved  # saved: clean
    builder._edit(lambda: builder.draft.hierarchy.rename(builder.draft.hierarchy.root.uid,
                                                         "unsaved"))
    builder.path_input.value = "mine.yaml"
    builder._load_clicked()  # Load asks too
    assert builder.discard.pending and builder.draft.hierarchy.root.name == "unsaved"
    builder.discard.answer(True)
    assert builder.draft.hierarchy.root.name == "saved" and not builder.unsaved


@pytest.fixture(scope="module")
def gates_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    scene = load_scene(GATES)
    planner = scene.planner(strategy="mcts", seed=7)
    path = tmp_path_factory.mktemp("rrd") / "gates.rrd"
    recorder = RunRecorder(path, scene, RunInfo("mcts", 7, 500, None, True))
    recorder.attach(planner)
    recorder.close(planner.run(budget=500, until_solved=True))
    return path


def test_replay_shows_each_iteration_and_plans_nothing(workbench: WorkbenchFactory,
                                                       gates_run: Path) -> None:
    run = load_run(gates_run)
    bench = workbench(SCENES / "pick_and_place.yaml", replay=gates_run)
    session = bench.session
    assert session.replaying and session.scene.domain == "gates"
    for n in (0, 5, run.committed // 2, run.committed):
        bench.replay.show_iteration(n)
        with session.lock:
            assert session.planner.iteration == n
            assert session.planner.tree.signature() == run.tree_at(n).signature()
    bench.replay.show_iteration(10)
    stats = run.stats_at(10)
    assert session.planner.policy.node_stats(0)["mu"] == pytest.approx(stats["mu"][0])
    session.step(5)
    session.run()
    time.sleep(0.5)
    assert session.planner.iteration == 10 and not session.running
    wait_until(lambda: bench.render.scene_view is not None
               and bench.render.scene_view.scene is session.scene, what="the recorded world")
    bench.replay.close()
    assert not session.replaying and session.scene.domain == "manipulation"
    assert len(session.planner.tree) == 1


def test_a_bad_recording_is_one_line(workbench: WorkbenchFactory, tmp_path: Path) -> None:
    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"not a recording at all")
    bench = workbench(GATES)
    scene = bench.session.scene
    assert not bench.replay.open(junk)
    assert bench.notices[-1].startswith(str(junk)) and "\n" not in bench.notices[-1]
    assert bench.session.scene is scene and not bench.session.replaying
    proc = subprocess.run([sys.executable, "-m", "hcsp", "app", "--port", "0", "--replay",
                           str(junk)], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(junk) in lines[0], proc.stderr


def test_the_domain_and_defaults_are_edited_as_yaml(workbench: WorkbenchFactory,
                                                     tmp_path: Path) -> None:
    bench = workbench(GATES, project_dir=tmp_path)
    builder, session = bench.builder, bench.session
    texts = builder.sections.texts()
    assert "type: gates" in texts["domain"] and "walls: 3" in texts["domain"]
    old_world = session.scene.world
    # not YAML, and a bad value: one line each, nothing changes
    assert not builder.apply_sections({**texts, "domain": "type: [gates"})
    assert bench.notices[-1].startswith(f"{GATES}: domain: not YAML at line")
    assert not builder.apply_sections({**texts, "domain": texts["domain"].replace(
        "walls: 3", "walls: 0")})
    assert "domain.params.walls" in bench.notices[-1] and "\n" not in bench.notices[-1]
    assert session.scene.world is old_world and not builder.unsaved
    # four walls and other defaults: a new world, planned with the new defaults
    four = texts["domain"].replace("walls: 3", "walls: 4")
    defaults = texts["defaults"].replace("seed: 0", "seed: 5").replace("strategy: mcts",
                                                                         "strategy: random")
    assert builder.apply_sections({"domain": four, "defaults": defaults})
    assert session.scene.world is not old_world and session.scene.world.n_walls == 4
    assert session.settings.seed == 5 and session.settings.strategy == "random"
    assert bench.controls.seed.value == 5 and builder.unsaved
    # later hierarchy edits validate in the new world; saving writes the new sections
    builder._edit(lambda: builder.draft.hierarchy.set_param(
        builder.draft.hierarchy.root.uid, "max_repeats", 4))
    assert builder.verdict.ok and session.scene.normalized["hierarchy"]["params"][
        "max_repeats"] == 4
    saved = read_scene_data(builder.save_to("four.yaml"))
    assert saved["domain"]["params"]["walls"] == 4 and saved["defaults"]["seed"] == 5
    session.run()
    wait_until(lambda: not session.running, timeout=60, what="the 4-wall run")
    assert session.solved
    with session.lock:  # refused while a run is in progress (as if one were)
        session._status.running = True
    assert not builder.apply_sections(builder.sections.texts())
    assert "pause the run first" in bench.notices[-1]
    session.pause()
    assert builder.apply_sections(builder.sections.texts())  # paused: allowed
