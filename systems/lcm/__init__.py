"""The systems that carry a run over LCM: status, wrench and command senders and receivers, and the robot's command watchdog."""
