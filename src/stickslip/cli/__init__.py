"""The ``stickslip`` command line: parsing and dispatch (:mod:`.main`, whose :func:`~stickslip.cli.main.main` is
the console script), ``animate``, ``reproduce`` and study files (:mod:`.studyfile`, :mod:`.study_command`)."""
