"""The systems that carry a run over LCM: status, wrench and command senders and receivers, the gravity that Franka's FCI adds, and the robot's command watchdog."""
