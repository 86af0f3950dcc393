"""`SimStation`: FeedingSim and its camera as a station, with exact ground truth, real physics
and real rendering."""

from __future__ import annotations

import mujoco
import numpy as np

from collector.expert.scoop import run_scoop
from collector.recording import contract
from collector.recording.types import FoodState, SpoonTipPose
from collector.sim import collision
from collector.sim.bowl_box import bowl_box_px
from collector.sim.conditions import POSITIONS_M
from collector.sim.feeding_sim import FeedingSim
from collector.sim.food_state import food_state
from collector.sim.ik import SpoonIK
from collector.sim.render import SceneCamera, pose_at
from collector.sim.scene import Scene, build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.station import Station


def truth_of_state(scene: Scene, qpos: np.ndarray) -> tuple[SpoonTipPose, FoodState]:
    """The spoon tip and food state of the state `qpos`, by posing a fresh MjData at it."""
    data = mujoco.MjData(scene.model)
    pose_at(scene.model, data, qpos)
    tip = SpoonTipPose.from_rotation(
        data.site_xpos[scene.tip_site_id], data.site_xmat[scene.tip_site_id].reshape(3, 3)
    )
    food_xyz = qpos[scene.food_qpos_adr[:, None] + np.arange(3)].reshape(-1, 3)
    cup = scene.cup_body_id
    T_world_bowl = scene.T_world_bowl(qpos)
    return tip, food_state(
        scene, food_xyz, data.xpos[cup], data.xmat[cup].reshape(3, 3), T_world_bowl
    )


def test_requested_frames_show_the_state_and_time_they_were_requested_at() -> None:
    scene = build_scene(SceneConfig(food_pieces=20))
    with SimStation(FeedingSim(scene)) as station:
        assert isinstance(station, Station)
        requested = []
        for frame_index in range(3):
            station.request_frame(frame_index)
            requested.append((station.time_s, station.sim.data.qpos.copy()))
            target = station.joint_targets_rad + np.array([0.05, -0.03, 0.0, 0.0, 0.0, 0.0])
            for _ in range(2):
                station.step(target)
        frames = station.wait_for_frames()
        assert station.ready_frames() == []

        assert [frame.frame_index for frame in frames] == [0, 1, 2]
        for frame, (time_s, qpos) in zip(frames, requested, strict=True):
            assert frame.time_s == time_s
            np.testing.assert_array_equal(frame.joint_positions_rad, qpos[scene.joint_qpos_adr])
            tip, state = truth_of_state(scene, qpos)
            truth = frame.ground_truth
            assert (truth.spoon_tip, truth.food_state) == (tip, state)
            assert truth.bowl_box == bowl_box_px(scene)
            assert truth.cup_height_m > truth.rim_height_m  # the cup starts above the bowl
        assert [frame.time_s for frame in frames] == [0.0, 2 / 60, 4 / 60]
        assert not np.array_equal(frames[0].rgb, frames[2].rgb)

        # The synchronous capture is the same frame as an asynchronous one of that instant.
        station.request_frame(3)
        [later] = station.wait_for_frames()
        now = station.capture_frame(3)
        np.testing.assert_array_equal(now.rgb, later.rgb)
        assert now.ground_truth == later.ground_truth and now.time_s == later.time_s
        with SceneCamera(scene) as camera:
            reference = mujoco.MjData(scene.model)
            pose_at(scene.model, reference, station.sim.data.qpos)
            np.testing.assert_array_equal(now.rgb, camera.render_rgb(reference))

        station.request_frame(4)
        station.reset()
        assert station.wait_for_frames() == [] and station.time_s == 0.0


def test_ground_truth_now_is_the_simulations_own() -> None:
    scene = build_scene(SceneConfig(food_pieces=20, seed=4))
    sim = FeedingSim(scene)
    station = SimStation(sim)
    truth = station.ground_truth()
    assert truth.food_state == sim.food_state()
    assert truth.success_score == sim.success_score()
    assert truth.spoon_tip == SpoonTipPose.from_rotation(*sim.tip_pose())
    assert truth.cup_height_m == float(sim.data.xpos[scene.cup_body_id][2])
    conditions = station.conditions
    placed = conditions.pop(contract.SCENE_KEY_PLACED_BOWL_XY)
    assert conditions == scene.config.to_dict()
    assert placed == list(scene.bowl_xy_m) and placed != list(POSITIONS_M["P1"])
    assert SceneConfig.from_dict(SimStation(sim).conditions) == scene.config
    assert (station.camera, station.camera_hz, station.control_hz) == (scene.intrinsics, 30, 60)


def touches_by_contact_loop(sim: FeedingSim) -> bool:
    """The bowl contact check one contact at a time, as a reference."""
    for contact in sim.data.contact[: sim.data.ncon]:
        bodies = sim.model.geom_bodyid[[contact.geom1, contact.geom2]]
        groups = sim.model.geom_contype[[contact.geom1, contact.geom2]]
        bowl = sim.scene.bowl_body_id
        if (bodies[0] == bowl and groups[1] == collision.ROBOT) or (
            bodies[1] == bowl and groups[0] == collision.ROBOT
        ):
            return True
    return False


def test_touches_bowl_is_the_contacts_of_the_arm_with_the_bowl_through_a_scoop() -> None:
    scene = build_scene(SceneConfig(food_pieces=20, seed=1))
    station = SimStation(FeedingSim(scene))
    touches = []

    def check() -> None:
        touches.append(station.ground_truth().touches_bowl)
        assert touches[-1] == touches_by_contact_loop(station.sim)

    run_scoop(station, scene, SpoonIK(), on_tick=check)
    assert any(touches) and not all(touches)  # the cup drags on the floor, and lifts off
