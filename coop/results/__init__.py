"""What a run leaves behind: the run directory, metrics computed from the truth, the recorder of
the truth rows, fault records, and the summary written at the end.
"""
