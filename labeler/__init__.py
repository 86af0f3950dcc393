"""The labeler: bowl boxes drawn, filled and verified over recorded frames, kept in a label
store, and handed to the trainer as boxes and masks or exported for other tools."""

from labeler.annotation import BoxSource, FrameAnnotation, LabeledBox
from labeler.app import create_app
from labeler.config import LabelerConfig
from labeler.export import ExportFormat, ExportResult, export_labels
from labeler.label_store import LabelingProgress, LabelStore, VersionConflict
from labeler.masks import box_mask, frame_boxes, frame_masks
from labeler.preannotate import preannotate_from_ground_truth, verify_frames
from labeler.sqlite_store import SqliteLabelStore, default_db_path
from labeler.voc_import import ImportReport, VocDocument, import_voc, read_voc_folder

__all__ = [
    "BoxSource",
    "ExportFormat",
    "ExportResult",
    "FrameAnnotation",
    "ImportReport",
    "LabelStore",
    "LabeledBox",
    "LabelerConfig",
    "LabelingProgress",
    "SqliteLabelStore",
    "VersionConflict",
    "VocDocument",
    "box_mask",
    "create_app",
    "default_db_path",
    "export_labels",
    "frame_boxes",
    "frame_masks",
    "import_voc",
    "preannotate_from_ground_truth",
    "read_voc_folder",
    "verify_frames",
]
