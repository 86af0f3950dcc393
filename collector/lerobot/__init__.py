"""Recordings as a LeRobot dataset (format v3.0): `avil-recordings export-lerobot`.

Reads recordings (`collector.recording`) and, for the verified-labels filter, the labeler's
store (`labeler`); writes Parquet with pyarrow and MP4 with PyAV (the `lerobot` extra).
"""
