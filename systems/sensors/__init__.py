"""The station's sensors and samplers: the two wrist-sensor models, the sampler, and the link's tick delays and stamps."""
