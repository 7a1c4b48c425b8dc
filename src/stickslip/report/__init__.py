"""Reading finished result folders: summary tables, the report's data and HTML page, the deviations from the
paper, ``reproduce``, and the animation of a recorded run (:mod:`.animate`).
"""
