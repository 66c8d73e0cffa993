"""The paper's demonstrations done by a simulated operator through the whole skin loop.

A **task** (:mod:`smi_console.demos.tasks`) is a scene and a list of steps, each a goal
for the robot (end-effector positions, grippers, the base) computed from what the
operator sees; the **operator** (:mod:`smi_console.demos.operator`) decides which contact
motion to perform on which patch, performs it with the simulated hand, watches the robot
and lets go or corrects itself; the **runner** (:mod:`smi_console.demos.runner`) ties
them to the live loop: hand → physics → skin → classifier → mapping → IK, grippers,
wheels. The operator never moves the robot itself.
"""
