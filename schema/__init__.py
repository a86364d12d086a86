"""The vocabulary and table layouts every other layer of Wayframe shares.

`schema` depends on nothing else in the project: frames, segments, poses, errors and the
pyarrow schemas of the stored tables live here.
"""
