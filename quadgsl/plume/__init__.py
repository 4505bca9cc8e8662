"""quadgsl.plume"""
