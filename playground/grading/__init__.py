"""A class: the grader (``grade``, ``gradechild``), its result files (``gradeoutput``,
``htmlreport``), ids (``ids``), the Gradescope bundle (``autograder``) and the student pack
(``export``). May import every other wing."""
