{
 "Hopper-v5": {
  "normalize": true,
  "n_envs": 1,
  "policy": "MlpPolicy",
  "n_timesteps": 1000000.0,
  "batch_size": 32,
  "n_steps": 512,
  "gamma": 0.999,
  "learning_rate": 9.80828e-05,
  "ent_coef": 0.00229519,
  "clip_range": 0.2,
  "n_epochs": 5,
  "gae_lambda": 0.99,
  "max_grad_norm": 0.7,
  "vf_coef": 0.835671,
  "policy_kwargs": "dict( log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU, net_arch=dict(pi=[256, 256], vf=[256, 256]) )"
 }
}