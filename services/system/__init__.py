"""The system as a whole: its configuration, building its nodes, and the supervisors that
run them (all in one process, or one process each), with the pipeline's measurements."""
