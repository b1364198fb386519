"""PSL frontier selection and the navigation policy (section 3.3, appendix A.4)."""
