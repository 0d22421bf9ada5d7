"""The pages: the instructor's tablet, the participant's kiosk, the virtual robot."""
