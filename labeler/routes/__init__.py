"""The labeler's API routes, one router per concern, all under `/api`: `recordings` (the
listing, recovery, a recording's annotations), `frames` (JPEG frames and mask images),
`labels` (saving, filling, verifying, pre-annotating; the class list) and `exchange`
(exports and imports). `state` is what they share, `responses` how they answer."""
