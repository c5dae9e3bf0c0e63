"""smabundle.design"""
