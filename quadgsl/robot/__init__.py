"""quadgsl.robot"""
