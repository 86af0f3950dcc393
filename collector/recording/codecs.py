"""The topics of a recording as a table: one `TopicCodec` per topic.

Each entry says which protobuf class the topic carries, how a value and its log time become a
message and how a message becomes the value again, and whether every recording has the topic:

- required on every frame: the camera image (JPEG bytes) and the joint states;
- ground truth, optional: the bowl box, the spoon tip and the food state. A recording declares
  the ones it carries (`EpisodeWriterConfig.ground_truth_topics`) by having their channels,
  and then has one message on each of them on every frame. A simulated station measures all
  three; a real camera and arm none.

The calibration is required too but not paired with frames: it is repeated at a low rate.
Writer, reader, index, verify and recovery iterate this table, so a new topic is one entry
here (its name and schema in `collector.recording.contract`) plus whatever produces it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.ImageAnnotations_pb2 import ImageAnnotations
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from google.protobuf.message import Message

from collector.recording import contract, messages
from collector.recording.types import BoxPx, CameraIntrinsics, FoodState, SpoonTipPose


@dataclass(frozen=True)
class TopicCodec:
    """One topic of the recording contract and how its values are encoded."""

    topic: str  # a contract.TOPIC_* name
    message_class: type[Message]  # its protobuf class; its full name is the topic's schema
    name: str  # the value's name: the `RecordedFrame` field and the `write_frame` keyword
    value_types: tuple[type, ...]  # what a value may be
    encode: Callable[[Any, int], Message]  # (value, log time in ns) -> message
    decode: Callable[[Any], Any]  # message -> value
    required: bool  # True: in every recording; False: ground truth a recording may lack

    def __post_init__(self) -> None:
        schema = self.message_class.DESCRIPTOR.full_name
        if schema != self.schema_name:
            raise ValueError(f"{self.topic}: {schema} is not the contract's {self.schema_name}")

    @property
    def schema_name(self) -> str:
        return contract.SCHEMA_BY_TOPIC[self.topic]

    def serialize(self, value: Any, log_time_ns: int) -> bytes:
        return self.encode(value, log_time_ns).SerializeToString()

    def parse(self, data: bytes) -> Any:
        """The value of a serialized message; protobuf's DecodeError or a ValueError when
        the bytes are not one."""
        return self.decode(self.message_class.FromString(data))


CAMERA_IMAGE = TopicCodec(
    contract.TOPIC_CAMERA_IMAGE,
    CompressedImage,
    "jpeg",
    (bytes,),
    messages.image_message,
    messages.jpeg_from_message,
    required=True,
)
JOINT_STATES = TopicCodec(
    contract.TOPIC_JOINT_STATES,
    JointStates,
    "joint_positions_rad",
    (np.ndarray,),
    messages.joints_message,
    messages.joints_from_message,
    required=True,
)
BOWL_BOX = TopicCodec(
    contract.TOPIC_BOWL_BOX,
    ImageAnnotations,
    "bowl_box",
    (BoxPx, type(None)),  # None: the bowl is out of view on this frame (an empty annotation)
    messages.bowl_box_message,
    messages.bowl_box_from_message,
    required=False,
)
SPOON_TIP = TopicCodec(
    contract.TOPIC_SPOON_TIP,
    PoseInFrame,
    "spoon_tip",
    (SpoonTipPose,),
    messages.spoon_tip_message,
    messages.spoon_tip_from_message,
    required=False,
)
FOOD_STATE = TopicCodec(
    contract.TOPIC_FOOD_STATE,
    messages.FoodStateMessage,
    "food_state",
    (FoodState,),
    # avil.FoodState has no timestamp field: the log time alone pairs it with its frame
    lambda state, _log_time_ns: messages.food_state_message(state),
    messages.food_state_from_message,
    required=False,
)
CAMERA_CALIBRATION = TopicCodec(
    contract.TOPIC_CAMERA_CALIBRATION,
    CameraCalibration,
    "camera",
    (CameraIntrinsics,),
    messages.calibration_message,
    messages.intrinsics_from_message,
    required=True,
)

FRAME_CODECS: tuple[TopicCodec, ...] = (CAMERA_IMAGE, JOINT_STATES, BOWL_BOX, SPOON_TIP, FOOD_STATE)
"""The paired topics, each with one message per camera frame at the frame's log time."""
CODECS: tuple[TopicCodec, ...] = (
    CAMERA_IMAGE,
    CAMERA_CALIBRATION,
    JOINT_STATES,
    BOWL_BOX,
    SPOON_TIP,
    FOOD_STATE,
)
"""Every topic of the contract, in the order the writer registers their channels."""
CODEC_BY_TOPIC: dict[str, TopicCodec] = {codec.topic: codec for codec in CODECS}

REQUIRED_TOPICS: tuple[str, ...] = tuple(codec.topic for codec in CODECS if codec.required)
"""Topics every recording has, the calibration among them."""
GROUND_TRUTH_TOPICS: tuple[str, ...] = tuple(
    codec.topic for codec in FRAME_CODECS if not codec.required
)
"""The optional paired topics; a recording from a simulated station has all of them."""


def recorded_codecs(ground_truth_topics: Iterable[str]) -> tuple[TopicCodec, ...]:
    """Every topic of a recording with `ground_truth_topics`, in table order: the order in
    which `EpisodeWriter` registers their schemas and channels, so the k-th has schema id and
    channel id k."""
    declared = set(ground_truth_topics)
    return tuple(codec for codec in CODECS if codec.required or codec.topic in declared)


def frame_codecs(ground_truth_topics: Iterable[str]) -> tuple[TopicCodec, ...]:
    """The paired topics of a recording with `ground_truth_topics` (others are ignored): the
    required ones and those, in table order."""
    declared = set(ground_truth_topics)
    return tuple(codec for codec in FRAME_CODECS if codec.required or codec.topic in declared)
