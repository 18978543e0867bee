"""What a run leaves behind: the logging face (:mod:`.runlog`), Rerun recordings
(:mod:`.rerun_log`, :mod:`.rerun_columns`, :mod:`.rrd_files`, :mod:`.view`), theory state
histories (:mod:`.theory_log` and the ``theory_history*`` modules) and reading a log back
(:mod:`.inspect`)."""
