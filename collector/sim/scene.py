"""Build and compile the MuJoCo model of one feeding episode from a `SceneConfig`.

World frame: origin at the robot base, which is bolted to the table top (z = 0); +y points
away from the robot over the table, +z up.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from collector.recording.contract import JOINT_NAMES
from collector.recording.types import CameraIntrinsics
from collector.sim import collision
from collector.sim.bowl import BOWL_BODY, BOWL_VISUAL_GEOM, add_bowl
from collector.sim.camera import (
    CAMERA_NAME,
    T_world_optical,
    intrinsics_from_config,
    project_points,
    rotation_world_mujoco_camera,
)
from collector.sim.conditions import BowlSpec, FoodSpec
from collector.sim.distractors import add_distractors, place_distractors
from collector.sim.food import FOOD_PIECE_PREFIX, add_food, piece_count
from collector.sim.robot import FLANGE_BODY, FLANGE_SITE, START_QPOS_RAD, load_ur5e_spec
from collector.sim.scene_config import SceneConfig
from collector.sim.spoon import CUP_BODY, TIP_SITE, SpoonSpec, add_spoon

TABLE_HEIGHT_M = 0.75
_TABLE_HALF_SIZE_M = (0.80, 0.62, 0.02)
_TABLE_CENTER_XY_M = (0.05, 0.38)


@dataclass(frozen=True)
class Scene:
    """A compiled model and where its named parts live in it."""

    config: SceneConfig
    model: mujoco.MjModel
    bowl: BowlSpec
    food: FoodSpec
    spoon: SpoonSpec
    bowl_xy_m: np.ndarray  # bowl centre placed on the table, world frame, after jitter
    distractor_xy_m: dict[str, np.ndarray]
    intrinsics: CameraIntrinsics
    T_world_cam: np.ndarray  # optical frame (x right, y down, z forward) in the world
    joint_qpos_adr: np.ndarray  # qpos index of each joint in JOINT_NAMES order
    joint_dof_adr: np.ndarray
    actuator_ids: np.ndarray  # position actuator of each joint, JOINT_NAMES order
    food_qpos_adr: np.ndarray  # first qpos index (x, y, z, then quaternion) of each piece
    food_dof_adr: np.ndarray
    cup_body_id: int
    tip_site_id: int
    camera_id: int
    bowl_body_id: int
    bowl_visual_geom_id: int
    bowl_qpos_adr: int | None  # first qpos index of a free bowl's joint; None: fixed bowl

    @property
    def food_count(self) -> int:
        return len(self.food_qpos_adr)

    def T_world_bowl(self, qpos: np.ndarray | None = None) -> np.ndarray:
        """The bowl frame (4x4) in the world in configuration `qpos` (None: as built): where
        it was placed when fixed, its free joint's pose when free."""
        T = np.eye(4)
        if self.bowl_qpos_adr is None or qpos is None:
            T[:2, 3] = self.bowl_xy_m
            return T
        pose = qpos[self.bowl_qpos_adr : self.bowl_qpos_adr + 7]
        T[:3, 3] = pose[:3]
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, pose[3:])
        T[:3, :3] = rotation.reshape(3, 3)
        return T


def build_scene(config: SceneConfig) -> Scene:
    """Build the scene `config` names; raises a one-line ValueError on bad names or MJCF."""
    bowl = config.conditions.bowl(config.bowl)
    food = config.conditions.food(config.food)
    nominal_xy = np.array(config.conditions.position_m(config.position))
    rng = np.random.default_rng(config.seed)
    bowl_xy = nominal_xy + rng.uniform(-config.jitter_m, config.jitter_m, size=2)
    spoon = SpoonSpec()

    spec = _robot_with_spoon_spec(config.robot_mjcf, spoon)
    _set_physics_and_visuals(spec, config)
    _add_room(spec)
    _add_camera(spec, config)
    add_bowl(
        spec,
        bowl,
        (bowl_xy[0], bowl_xy[1]),
        material=f"bowl_{bowl.name}",
        fixed=config.bowl_fixed,
    )
    count = piece_count(bowl, food) if config.food_pieces is None else config.food_pieces
    add_food(spec, bowl, food, count, (bowl_xy[0], bowl_xy[1]), rng)
    distractor_xy: dict[str, np.ndarray] = {}
    if config.distractors:
        distractor_xy = place_distractors(
            config.conditions.distractor_set(config.distractor_set),
            bowl_xy,
            bowl.top_radius_m,
            _start_tip_xy_m(config.robot_mjcf),
            np.array(config.camera.pos_m[:2]),
            _in_camera_view(config),
            rng,
        )
        add_distractors(spec, distractor_xy, yaw_rad=float(rng.uniform(-np.pi, np.pi)))
    _add_materials(spec, bowl)
    model = spec.compile()
    return _index_scene(config, model, bowl, food, spoon, bowl_xy, distractor_xy)


def _robot_with_spoon_spec(robot_mjcf: Path | None, spoon: SpoonSpec) -> mujoco.MjSpec:
    spec = load_ur5e_spec(robot_mjcf)
    spec.add_material(name="spoon_steel", rgba=[0.78, 0.79, 0.81, 1], specular=0.9, shininess=0.8)
    flange_site = next(site for site in spec.sites if site.name == FLANGE_SITE)
    add_spoon(spec.body(FLANGE_BODY), flange_site, "spoon_steel", spoon)
    return spec


@functools.lru_cache(maxsize=4)
def build_arm_model(robot_mjcf: Path | None = None) -> mujoco.MjModel:
    """The arm and spoon alone (no table, bowl or food), world frame as in the scene: the
    model inverse kinematics and forward kinematics work on. Its qpos is JOINT_NAMES order."""
    model = _robot_with_spoon_spec(robot_mjcf, SpoonSpec()).compile()
    order = [int(model.joint(name).qposadr[0]) for name in JOINT_NAMES]
    if order != list(range(len(JOINT_NAMES))):
        raise ValueError(f"{robot_mjcf}: joints must appear in the order {', '.join(JOINT_NAMES)}")
    return model


def _start_tip_xy_m(robot_mjcf: Path | None) -> np.ndarray:
    """The spoon tip's (x, y) at the start configuration, from forward kinematics."""
    model = build_arm_model(robot_mjcf)
    data = mujoco.MjData(model)
    data.qpos[:] = START_QPOS_RAD
    mujoco.mj_kinematics(model, data)
    return data.site(TIP_SITE).xpos[:2].copy()


def _in_camera_view(config: SceneConfig, margin_px: float = 12.0) -> Callable[[np.ndarray], bool]:
    """Whether a table spot (x, y) projects inside the image, `margin_px` from its edges."""
    intrinsics = intrinsics_from_config(config.camera)
    T_world_cam = T_world_optical(config.camera)

    def in_view(spot_xy_m: np.ndarray) -> bool:
        pixel, depth = project_points(
            np.array([spot_xy_m[0], spot_xy_m[1], 0.0]), T_world_cam, intrinsics
        )
        u, v = pixel[0]
        return bool(
            depth[0] > 0
            and margin_px <= u <= intrinsics.width_px - margin_px
            and margin_px <= v <= intrinsics.height_px - margin_px
        )

    return in_view


def _set_physics_and_visuals(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    """The CG solver, which stays real-time with hundreds of food contacts where MuJoCo's
    default Newton solver falls far behind; fast visuals for the recorded camera: no
    shadows, no MSAA, low-detail spheres."""
    spec.option.timestep = config.timestep_s
    spec.option.solver = mujoco.mjtSolver.mjSOL_CG
    spec.option.iterations = 30
    spec.option.ls_iterations = 10
    spec.option.tolerance = 1e-6
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    quality = spec.visual.quality
    quality.shadowsize = 0
    quality.offsamples = 0
    quality.numslices = 10
    quality.numstacks = 6
    spec.visual.global_.offwidth = max(640, config.camera.width_px)
    spec.visual.global_.offheight = max(480, config.camera.height_px)
    spec.visual.headlight.ambient = [0.25, 0.25, 0.25]
    spec.visual.headlight.diffuse = [0.35, 0.35, 0.35]
    spec.visual.headlight.specular = [0.1, 0.1, 0.1]
    for light in spec.lights:
        light.castshadow = False


def _add_room(spec: mujoco.MjSpec) -> None:
    """Floor, a table whose top is the world's z = 0, and a ceiling light."""
    spec.add_material(name="floor", rgba=[0.42, 0.43, 0.45, 1])
    spec.add_material(name="table_top", rgba=[0.72, 0.60, 0.46, 1], specular=0.1)
    spec.add_material(name="table_leg", rgba=[0.30, 0.30, 0.32, 1])
    world = spec.worldbody
    floor = world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3, 3, 0.1],
        pos=[0, 0, -TABLE_HEIGHT_M],
        material="floor",
    )
    hx, hy, hz = _TABLE_HALF_SIZE_M
    cx, cy = _TABLE_CENTER_XY_M
    table = world.add_geom(
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, hz],
        pos=[cx, cy, -hz],
        material="table_top",
    )
    spec.add_material(name="wall", rgba=[0.80, 0.80, 0.78, 1])
    wall = world.add_geom(
        name="back_wall",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3, 1.5, 0.1],
        pos=[0, -0.9, 0.75],
        quat=[0.7071068, -0.7071068, 0, 0],
        material="wall",
    )
    collision.make_visual_only(wall)
    geoms = [floor, table]
    leg_half_height = (TABLE_HEIGHT_M - 2 * hz) / 2
    for sx in (-1, 1):
        for sy in (-1, 1):
            geoms.append(
                world.add_geom(
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    size=[0.03, 0.03, leg_half_height],
                    pos=[cx + sx * (hx - 0.05), cy + sy * (hy - 0.05), -2 * hz - leg_half_height],
                    material="table_leg",
                )
            )
    for geom in geoms:
        collision.assign(geom, collision.ENVIRONMENT)
    world.add_light(
        name="ceiling",
        pos=[0.1, 0.6, 1.6],
        dir=[0, -0.2, -1],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        castshadow=False,
        diffuse=[0.55, 0.55, 0.55],
        specular=[0.2, 0.2, 0.2],
    )


def _add_camera(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    rotation = rotation_world_mujoco_camera(config.camera)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    spec.worldbody.add_camera(
        name=CAMERA_NAME,
        pos=list(config.camera.pos_m),
        quat=quat,
        fovy=config.camera.fovy_deg,
    )


def _add_materials(spec: mujoco.MjSpec, bowl: BowlSpec) -> None:
    shine = 0.9 if bowl.transparent else 0.3
    spec.add_material(
        name=f"bowl_{bowl.name}",
        rgba=list(bowl.rgba),
        specular=shine,
        shininess=shine,
        reflectance=0.0,
    )


def _index_scene(
    config: SceneConfig,
    model: mujoco.MjModel,
    bowl: BowlSpec,
    food: FoodSpec,
    spoon: SpoonSpec,
    bowl_xy: np.ndarray,
    distractor_xy: dict[str, np.ndarray],
) -> Scene:
    joints = [model.joint(name) for name in JOINT_NAMES]
    joint_ids = [joint.id for joint in joints]
    actuator_of_joint = {int(model.actuator_trnid[index, 0]): index for index in range(model.nu)}
    food_bodies = [
        model.body(index)
        for index in range(model.nbody)
        if model.body(index).name.startswith(FOOD_PIECE_PREFIX)
    ]
    food_joints = [int(model.body_jntadr[body.id]) for body in food_bodies]
    bowl_joint = int(model.body_jntadr[model.body(BOWL_BODY).id])
    return Scene(
        config=config,
        model=model,
        bowl=bowl,
        food=food,
        spoon=spoon,
        bowl_xy_m=bowl_xy,
        distractor_xy_m=distractor_xy,
        intrinsics=intrinsics_from_config(config.camera),
        T_world_cam=T_world_optical(config.camera),
        joint_qpos_adr=np.array([int(joint.qposadr[0]) for joint in joints]),
        joint_dof_adr=np.array([int(joint.dofadr[0]) for joint in joints]),
        actuator_ids=np.array([actuator_of_joint[joint_id] for joint_id in joint_ids]),
        food_qpos_adr=np.array([int(model.jnt_qposadr[j]) for j in food_joints], dtype=int),
        food_dof_adr=np.array([int(model.jnt_dofadr[j]) for j in food_joints], dtype=int),
        cup_body_id=model.body(CUP_BODY).id,
        tip_site_id=model.site(TIP_SITE).id,
        camera_id=model.camera(CAMERA_NAME).id,
        bowl_body_id=model.body(BOWL_BODY).id,
        bowl_visual_geom_id=model.geom(BOWL_VISUAL_GEOM).id,
        bowl_qpos_adr=None if bowl_joint < 0 else int(model.jnt_qposadr[bowl_joint]),
    )
