kind: navigation
robots: &a
  - {position_m: *a}
