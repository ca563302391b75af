"""Force tasks on a surface: the contact task (``!Surface``), the phases' source, the hybrid motion/force block and the contact force meter."""
