"""avil labeler: bowl boxes over recorded frames, masks and exports (a LabelImg replacement).

Public API for the trainer and the pipeline:

- `labeler.masks`: `frame_boxes`, `frame_masks`, `box_mask`
- `labeler.preannotate`: `preannotate_from_ground_truth`, `verify_frames`
- `labeler.label_store`: `LabelStore`, `VersionConflict`
- `labeler.sqlite_store`: `SqliteLabelStore`, `default_db_path`

The web app is `labeler.app.create_app(LabelerConfig)`; the command is `avil-label`.
"""
