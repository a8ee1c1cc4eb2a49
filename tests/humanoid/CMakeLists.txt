# tests/humanoid: the humanoid's walking-pattern blocks and leg kinematics (sim/humanoid/gait)...
gaitlab_add_test(test_humanoid_gait LABEL unit SOURCES test_gait.cpp LIBS gaitlab_humanoid_gait)
# ...and the humanoid core itself (sim/humanoid): the URDF loader and the ODE model with its sensors.
gaitlab_add_test(test_humanoid_model LABEL unit SOURCES test_humanoid_model.cpp test_walking.cpp LIBS gaitlab_sim_humanoid Threads::Threads)
# ...and task hubo-step, which puts the controller's sway in a learner's hands (host/env).
gaitlab_add_test(test_hubo_task LABEL unit SOURCES test_hubo_task.cpp LIBS gaitlab_env gaitlab_sim_humanoid)
# ...and seed 000's two agents on it (host/app/hubo_learning): rewards, determinism, save/resume.
gaitlab_add_test(test_hubo_learning LABEL unit SOURCES test_hubo_learning.cpp LIBS gaitlab_app)
