"""Independent references for the tests (nothing imported from stickslip)."""
