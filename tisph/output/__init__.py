"""What a run writes and draws: snapshots in the SWIFT layout (io), checkpoints, the SWIFT export,
images, colours, frame sequences and video, and the one write layer every file goes through
(atomic: a temporary name, then a rename).  It reads the numerics' data, never the scenes or the
command line (docs/architecture.md)."""
