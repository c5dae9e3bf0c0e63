"""smabundle.control"""
