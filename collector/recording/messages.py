"""Encoding of recording values as protobuf messages, and back.

Everything uses the Foxglove protobuf schemas, so Foxglove Studio shows a recording without
a plug-in: the image (`CompressedImage`), its calibration (`CameraCalibration`), the joint
positions (`JointStates`), the bowl box drawn on the image (`ImageAnnotations`) and the spoon
tip (`PoseInFrame`). The food-state counts have no Foxglove schema; they are a four-field
protobuf message of our own, `avil.FoodState`, built here from a descriptor (protobuf keeps it
self-describing in the file, so any protobuf MCAP reader decodes it and Foxglove plots it).
`collector.recording.codecs` says which of these each topic uses.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.ImageAnnotations_pb2 import ImageAnnotations
from foxglove_schemas_protobuf.JointState_pb2 import JointState
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.KeyValuePair_pb2 import KeyValuePair
from foxglove_schemas_protobuf.Point2_pb2 import Point2
from foxglove_schemas_protobuf.PointsAnnotation_pb2 import PointsAnnotation
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.TextAnnotation_pb2 import TextAnnotation
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.timestamp_pb2 import Timestamp

from collector.recording import contract
from collector.recording.types import BoxPx, CameraIntrinsics, FoodState, SpoonTipPose

_BOX_COLOR = Color(r=1.0, g=0.85, b=0.0, a=1.0)
_BOX_THICKNESS_PX = 2.0
_LABEL_FONT_SIZE_PX = 12.0
_FOOD_STATE_FIELDS = ("in_spoon", "in_bowl", "spilled", "elsewhere")  # piece counts


def _food_state_message_class() -> type[Any]:
    package, name = contract.SCHEMA_BY_TOPIC[contract.TOPIC_FOOD_STATE].split(".")
    file_proto = descriptor_pb2.FileDescriptorProto(
        name=f"{package}/{name}.proto", package=package, syntax="proto3"
    )
    message_proto = file_proto.message_type.add(name=name)
    for number, field_name in enumerate(_FOOD_STATE_FIELDS, start=1):
        message_proto.field.add(
            name=field_name,
            number=number,
            type=descriptor_pb2.FieldDescriptorProto.TYPE_UINT32,
            label=descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL,
        )
    pool = descriptor_pool.DescriptorPool()
    pool.Add(file_proto)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(f"{package}.{name}"))


FoodStateMessage = _food_state_message_class()
"""The protobuf class of `avil.FoodState` (four uint32 piece counts)."""


def _timestamp(log_time_ns: int) -> Timestamp:
    stamp = Timestamp()
    stamp.FromNanoseconds(log_time_ns)
    return stamp


def encode_jpeg(rgb: np.ndarray, quality: int) -> bytes:
    """JPEG bytes of an HxWx3 uint8 RGB image."""
    ok, encoded = cv2.imencode(
        ".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality]
    )
    if not ok:
        raise ValueError("JPEG encoding failed")
    return encoded.tobytes()


def decode_jpeg(jpeg: bytes) -> np.ndarray:
    """The HxWx3 uint8 RGB image of JPEG bytes."""
    bgr = cv2.imdecode(np.frombuffer(jpeg, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError("not a decodable JPEG image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def image_message(jpeg: bytes, log_time_ns: int) -> CompressedImage:
    return CompressedImage(
        timestamp=_timestamp(log_time_ns),
        frame_id=contract.CAMERA_FRAME_ID,
        data=jpeg,
        format=contract.IMAGE_FORMAT,
    )


def calibration_message(intrinsics: CameraIntrinsics, log_time_ns: int) -> CameraCalibration:
    fx, fy, cx, cy = intrinsics.fx_px, intrinsics.fy_px, intrinsics.cx_px, intrinsics.cy_px
    return CameraCalibration(
        timestamp=_timestamp(log_time_ns),
        frame_id=contract.CAMERA_FRAME_ID,
        width=intrinsics.width_px,
        height=intrinsics.height_px,
        distortion_model=contract.DISTORTION_MODEL,
        D=[0.0] * 5,
        K=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P=[fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    )


def joints_message(positions_rad: np.ndarray, log_time_ns: int) -> JointStates:
    positions = np.asarray(positions_rad, dtype=np.float64)
    if positions.shape != (len(contract.JOINT_NAMES),):
        raise ValueError(
            f"expected {len(contract.JOINT_NAMES)} joint positions, got {positions.shape}"
        )
    return JointStates(
        timestamp=_timestamp(log_time_ns),
        joints=[
            JointState(name=name, position=float(position))
            for name, position in zip(contract.JOINT_NAMES, positions, strict=True)
        ],
    )


def bowl_box_message(box: BoxPx | None, log_time_ns: int) -> ImageAnnotations:
    """The box as a closed yellow polygon labelled "bowl"; no annotation when `box` is None."""
    stamp = _timestamp(log_time_ns)
    if box is None:
        return ImageAnnotations(timestamp=stamp)
    corners = (
        (box.x_min, box.y_min),
        (box.x_max, box.y_min),
        (box.x_max, box.y_max),
        (box.x_min, box.y_max),
    )
    outline = PointsAnnotation(
        timestamp=stamp,
        type=PointsAnnotation.Type.LINE_LOOP,
        points=[Point2(x=x, y=y) for x, y in corners],
        outline_color=_BOX_COLOR,
        thickness=_BOX_THICKNESS_PX,
        metadata=[KeyValuePair(key=contract.ANNOTATION_LABEL_KEY, value=contract.BOWL_LABEL)],
    )
    label = TextAnnotation(
        timestamp=stamp,
        position=Point2(x=box.x_min, y=box.y_min - _BOX_THICKNESS_PX),
        text=contract.BOWL_LABEL,
        font_size=_LABEL_FONT_SIZE_PX,
        text_color=_BOX_COLOR,
    )
    return ImageAnnotations(timestamp=stamp, points=[outline], texts=[label])


def spoon_tip_message(pose: SpoonTipPose, log_time_ns: int) -> PoseInFrame:
    (x, y, z), (qx, qy, qz, qw) = pose.position_m, pose.orientation_xyzw
    return PoseInFrame(
        timestamp=_timestamp(log_time_ns),
        frame_id=contract.WORLD_FRAME_ID,
        pose=Pose(position=Vector3(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw)),
    )


def food_state_message(state: FoodState) -> Any:
    return FoodStateMessage(**{name: getattr(state, name) for name in _FOOD_STATE_FIELDS})


def jpeg_from_message(message: CompressedImage) -> bytes:
    if message.format != contract.IMAGE_FORMAT:
        raise ValueError(f"image format is {message.format!r}, expected {contract.IMAGE_FORMAT!r}")
    return message.data


def joints_from_message(message: JointStates) -> np.ndarray:
    """Joint positions (rad) in `contract.JOINT_NAMES` order, whatever order the message has."""
    by_name = {joint.name: joint.position for joint in message.joints}
    if sorted(by_name) != sorted(contract.JOINT_NAMES) or len(message.joints) != len(by_name):
        raise ValueError(
            f"joint names {[joint.name for joint in message.joints]} are not the UR5e's"
        )
    positions_rad = np.array([by_name[name] for name in contract.JOINT_NAMES], dtype=np.float64)
    positions_rad.flags.writeable = False  # readers cache frames; copy to modify
    return positions_rad


def bowl_box_from_message(message: ImageAnnotations) -> BoxPx | None:
    """The box of the annotation labelled "bowl"; None when there is none."""
    for outline in message.points:
        labels = {
            pair.value for pair in outline.metadata if pair.key == contract.ANNOTATION_LABEL_KEY
        }
        if contract.BOWL_LABEL in labels:
            xs = [point.x for point in outline.points]
            ys = [point.y for point in outline.points]
            return BoxPx(min(xs), min(ys), max(xs), max(ys))
    return None


def spoon_tip_from_message(message: PoseInFrame) -> SpoonTipPose:
    position, orientation = message.pose.position, message.pose.orientation
    return SpoonTipPose(
        (position.x, position.y, position.z),
        (orientation.x, orientation.y, orientation.z, orientation.w),
    )


def food_state_from_message(message: Any) -> FoodState:
    return FoodState(*(getattr(message, name) for name in _FOOD_STATE_FIELDS))


def intrinsics_from_message(message: CameraCalibration) -> CameraIntrinsics:
    fx, _, cx, _, fy, cy, *_ = message.K
    return CameraIntrinsics(message.width, message.height, fx, fy, cx, cy)
