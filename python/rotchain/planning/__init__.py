"""Planning: from rest into a rotation mode (``docs/planning.md``).

- :mod:`.planner`: :func:`~rotchain.plan`, which makes a plan segment by segment
- :mod:`.plans`: the plan, and its file
- :mod:`.targets`: a plan's start and goals, and the atlas's grid points they stand for
- :mod:`.options`: the planner's options, checked
- :mod:`.folds`: the regions of the cube that folds bound, which no quasi-static leg leaves
- :mod:`.graph`: the candidate legs between the configurations a plan may pass through
- :mod:`.lazy_search`: the search of that graph, checking the legs of each path it finds
- :mod:`.legs`: the leg checks, continuation with ``lambda_max`` and gains along each leg
- :mod:`.quasi_static`: the timing of quasi-static legs and the configuration planned along them
- :mod:`.dynamic_legs`: legs through a fold, their routes, launches and goals
- :mod:`.dynamic_leg_search`: the search for a dynamic leg in the continuous controls
- :mod:`.stitching`: plans and dynamic legs joined end to end
- :mod:`.mode_survey`: every mode an atlas holds, tried from rest
- :mod:`.feedback_planner`: plans through what the closed loop holds, with a gain schedule
- :mod:`.held_search`: the closed-loop atlas's grid as a graph, searched lazily
- :mod:`.held_walk`: walks in the cube, sampled by the shape's change and timed by its speed
- :mod:`.transfer`: the top's optimised motion from one steady shape to another where no walk follows the shape
"""
