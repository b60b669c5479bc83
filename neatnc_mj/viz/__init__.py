"""Pictures of what a robot did: frames, the heads-up panel, MP4, maze maps and figures."""
