"""quadgsl.search"""
