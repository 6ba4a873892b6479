"""The studies: the paper's (section IV, ``biped-slip reproduce``), its claim answered, and the design
and terrain studies (``biped-slip study NAME``).

* :mod:`~biped_slip.studies.paper` - the paper's five cases; :mod:`~biped_slip.studies.series_stiffness`,
  :mod:`~biped_slip.studies.claim`, :mod:`~biped_slip.studies.torso` - what ``reproduce`` adds
  beyond the paper; :mod:`~biped_slip.studies.reproduce` - all of it into one folder of figures,
  tables and trajectories;
* :mod:`~biped_slip.studies.registry` - the design studies by name (:data:`STUDIES`):
  :mod:`~biped_slip.studies.motors`, :mod:`~biped_slip.studies.springs`,
  :mod:`~biped_slip.studies.paper_posture`, :mod:`~biped_slip.studies.robustness`,
  :mod:`~biped_slip.studies.random_ground`;
* :mod:`~biped_slip.studies.swing_store` - a developer's tool that stores the clearance swing's shapes.
"""

#: The design studies ``biped-slip study NAME`` runs (:func:`~biped_slip.studies.registry.design_study`).
STUDIES = ("gear-ratio", "speed", "springs", "paper-posture", "robustness", "random-ground")
