"""Feedback through the top end (``docs/control.md``): the chain as a plant whose input is
the robot's motion of the top, its slow part, how well the top reaches each mode, a sampled
controller that holds an equilibrium the chain cannot hold alone, what a camera sees and
the estimator that rebuilds the state from it, the loop they close, and its file.

- :mod:`.plant`: :class:`~rotchain.control.plant.Plant`, the linearised chain with the top as input
- :mod:`.reduction`: the plant's slow modes, the stiff links' axial ones held quasi-static
- :mod:`.controllability`: each mode's input gain from the top
- :mod:`.sampled`: the plant as a sampled, delayed loop sees it
- :mod:`.lqr`: weights in physical units, and the controller's design
- :mod:`.sensing`: markers along the chain and how well they see each mode
- :mod:`.kalman`: the steady-state Kalman filter on the markers
- :mod:`.feedback`: the controller fed by the estimator, and the loop's spectrum
- :mod:`.export`: the controller and estimator as one discrete-time system in a file
- :mod:`.closed_loop`: the chain held by the loop in rotchain's simulator, over the uncertainty
- :mod:`.mujoco_loop`: the same loop closed in MuJoCo, a hold or a plan's schedule
- :mod:`.arm_check`: an arm following a held run's or a tracked plan's corrected path, joint by joint
- :mod:`.mujoco_arm_hold`: the loop closed through the arm in MuJoCo
- :mod:`.held_atlas`: the loop's verdict over an atlas's grid
- :mod:`.schedule`: loops along a path, the estimate carried from one to the next, schedules joined end to end
- :mod:`.run_schedule`: loops along a run that is no walk through steady shapes, such as a transfer
- :mod:`.tracking`: a plan executed with the schedule's loops closed
- :mod:`.basin`: the start deviations a schedule's loops still bring into the goal
- :mod:`.tracking_robustness`: its robustness over the uncertainty and against the camera
- :mod:`.history`: a timed history of controls held with feedback from a time on
"""
