{
 "Ant-v5": {
  "normalize": true,
  "n_timesteps": 1000000.0,
  "policy": "MlpPolicy"
 }
}