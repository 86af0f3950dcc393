"""A Playwright operator that records demonstrations through the real teleop page.

It drives the page with the keyboard only (the jog keys and episode keys the page lists),
and plans its scoop from the scene it chose on the page, with the scripted expert's scoop
geometry (`collector.expert.scoop`) as the template for where the cup goes.
"""
