"""avil labeler: bowl boxes over recorded frames, masks and exports."""
