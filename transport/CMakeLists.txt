# placeholder: filled in by the multi-process work (issue 4)
