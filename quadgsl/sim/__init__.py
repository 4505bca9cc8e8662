"""quadgsl.sim"""
