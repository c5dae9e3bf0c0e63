"""smabundle.report"""
