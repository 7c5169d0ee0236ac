"""The thesis' reported results (Tables 7-13), for printing beside ours.

Joint order of every row: lumbar extension, hip flexion right, hip flexion left, knee
right, knee left, ankle right, ankle left (as :data:`~mtg_envs.ocp.tracking.TABLE_JOINTS`),
then the mean. Coordinates in degrees, torques in N m. Source: the thesis, section 4.2.
"""

TABLE7_Q = {"A": (0.81, 2.66, 1.83, 1.86, 0.91, 3.16, 8.84, 2.87),
            "B": (1.12, 3.39, 2.82, 2.60, 1.98, 3.23, 6.43, 3.08),
            "C": (0.73, 2.82, 1.74, 2.02, 1.12, 3.23, 6.58, 2.60),
            "D": (0.79, 3.43, 2.11, 3.09, 2.69, 3.66, 6.76, 3.22)}
TABLE8_TAU = {"A": (8.97, 10.41, 8.84, 4.77, 5.17, 2.17, 3.04, 6.20),
              "B": (5.84, 7.22, 6.33, 3.89, 3.70, 2.10, 3.02, 4.59),
              "C": (8.53, 10.62, 9.74, 4.80, 5.44, 2.16, 3.33, 6.37),
              "D": (7.61, 10.33, 9.76, 5.37, 5.70, 1.55, 3.23, 6.22)}
TABLE9_Q = {"with": (1.79, 1.87, 3.12, 2.06, 6.92, 2.99, 5.20, 3.42),
            "without": (1.12, 3.39, 2.82, 2.60, 1.98, 3.23, 6.43, 3.08)}
TABLE10_TAU = {"with": (7.27, 6.98, 7.21, 3.21, 3.72, 1.98, 2.93, 4.76),
               "without": (5.84, 7.22, 6.33, 3.89, 3.70, 2.10, 3.02, 4.59)}
TABLE11_Q = {"TD": (0.41, 0.47, 0.46, 0.64, 0.61, 0.84, 0.70, 0.59),
             "MTG": (1.12, 3.39, 2.82, 2.60, 1.98, 3.23, 6.43, 3.08)}
TABLE12_TAU = {"TD": (3.95, 4.54, 6.15, 2.49, 2.16, 1.79, 1.94, 3.29),
               "MTG": (5.84, 7.22, 6.33, 3.89, 3.70, 2.10, 3.02, 4.59)}
TABLE13 = {"TD": {"time_s": 2.91, "iterations": 23}, "MTG": {"time_s": 92.87, "iterations": 1403}}
