"""Exact top-k ranking: lower bounds (LB_Kim, LB_Keogh) and the search loop that visits documents by bound."""
