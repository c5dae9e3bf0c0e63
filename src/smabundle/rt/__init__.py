"""smabundle.rt"""
