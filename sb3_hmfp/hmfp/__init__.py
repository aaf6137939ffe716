from sb3_hmfp.hmfp.hmfp import HMFP
from sb3_hmfp.hmfp.policies import CnnPolicy, HMFPPolicy, MlpPolicy, MultiInputPolicy

__all__ = ["HMFP", "CnnPolicy", "HMFPPolicy", "MlpPolicy", "MultiInputPolicy"]
