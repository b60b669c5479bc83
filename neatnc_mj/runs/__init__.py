"""Run folders: the files a run holds, read, validated and written atomically."""
