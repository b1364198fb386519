"""PSL frontier selection and the navigation policy; emits Twist commands."""
