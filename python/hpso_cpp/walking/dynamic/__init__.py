"""Walking under physics: a ZMP preview-control biped in PyBullet."""
