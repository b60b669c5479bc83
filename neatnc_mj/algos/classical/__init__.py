"""Written controllers that need no training: what a learned navigator is compared with."""
